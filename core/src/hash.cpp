#include "pelt/core/hash.h"

#include <openssl/evp.h>

#include "pelt/core/error.h"

namespace pelt {

struct Sha256::State {
    struct ContextDeleter {
        void operator()(EVP_MD_CTX* context) const { EVP_MD_CTX_free(context); }
    };
    std::unique_ptr<EVP_MD_CTX, ContextDeleter> context{EVP_MD_CTX_new()};
    bool spent = false;
};

Sha256::Sha256() : state_(std::make_unique<State>()) {
    if (!state_->context || EVP_DigestInit_ex(state_->context.get(), EVP_sha256(), nullptr) != 1) {
        throw Error("SHA-256: libcrypto could not start a digest");
    }
}

Sha256::~Sha256() = default;
Sha256::Sha256(Sha256&&) noexcept = default;
Sha256& Sha256::operator=(Sha256&&) noexcept = default;

Sha256& Sha256::update(std::span<const std::byte> bytes) {
    if (!state_ || state_->spent) {
        throw Error("SHA-256: update after hex_digest");
    }
    if (EVP_DigestUpdate(state_->context.get(), bytes.data(), bytes.size()) != 1) {
        throw Error("SHA-256: libcrypto failed to hash " + std::to_string(bytes.size()) + " bytes");
    }
    return *this;
}

Sha256& Sha256::update(std::string_view text) {
    return update(std::as_bytes(std::span(text.data(), text.size())));
}

std::string Sha256::hex_digest() {
    if (!state_ || state_->spent) {
        throw Error("SHA-256: hex_digest called twice");
    }
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int length = 0;
    if (EVP_DigestFinal_ex(state_->context.get(), digest, &length) != 1 || length != 32) {
        throw Error("SHA-256: libcrypto failed to finish the digest");
    }
    state_->spent = true;
    constexpr char digits[] = "0123456789abcdef";
    std::string hex;
    hex.reserve(2 * length);
    for (unsigned int i = 0; i < length; ++i) {
        hex += digits[digest[i] >> 4];
        hex += digits[digest[i] & 0xf];
    }
    return hex;
}

std::string sha256_hex(std::span<const std::byte> bytes) {
    return Sha256().update(bytes).hex_digest();
}

std::string sha256_hex(std::string_view text) {
    return Sha256().update(text).hex_digest();
}

} // namespace pelt
