// The bake cache's pieces without a GPU: SHA-256 against the FIPS 180-2 test vectors, the key's
// sensitivity to every input, and an entry's verification (docs/bake.md "Bake cache").
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pelt/bake/cache.h"
#include "pelt/core/error.h"

namespace {

namespace fs = std::filesystem;
using pelt::sha256_hex;
using pelt::bake::Backend;
using pelt::bake::BakeCache;
using pelt::bake::BakeConfig;
using pelt::bake::CacheLookup;
using pelt::bake::DensityVolume;
using State = CacheLookup::State;

std::vector<std::byte> bytes_of(const std::string& text) {
    const auto view = std::as_bytes(std::span(text.data(), text.size()));
    return {view.begin(), view.end()};
}

TEST(Sha256, StandardVectors) {
    EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    // Two blocks: the padding does not fit after the 56 bytes.
    EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
              "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    EXPECT_EQ(sha256_hex(std::string(1000000, 'a')),
              "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// Pieces of every length across the block boundaries hash like the whole.
TEST(Sha256, PiecesHashLikeTheWhole) {
    std::string text;
    std::mt19937 rng(7);
    for (int i = 0; i < 300; ++i) {
        text += char(rng() & 0xff);
    }
    const std::string whole = sha256_hex(text);
    for (size_t piece = 1; piece <= 130; piece += 3) {
        pelt::Sha256 hash;
        for (size_t start = 0; start < text.size(); start += piece) {
            hash.update(std::string_view(text).substr(start, piece));
        }
        EXPECT_EQ(hash.hex_digest(), whole) << "piece " << piece;
    }
    for (size_t length = 50; length < 70; ++length) {
        EXPECT_NE(sha256_hex(text.substr(0, length)), sha256_hex(text.substr(0, length + 1)));
    }
}

BakeConfig with(const std::string& assignment) {
    nlohmann::json json = pelt::bake::to_json(pelt::bake::default_config());
    pelt::bake::apply_override(json, assignment);
    return pelt::bake::parse_config(json);
}

TEST(BakeKey, EqualInputsGiveEqualKeys) {
    const std::string key = pelt::bake::bake_key(pelt::bake::default_config(), Backend::gpu);
    EXPECT_EQ(key.size(), 64u);
    EXPECT_EQ(pelt::bake::bake_key(pelt::bake::default_config(), Backend::gpu), key);
    // The same config reached another way (a round trip through its JSON, an override to the default).
    EXPECT_EQ(pelt::bake::bake_key(
                  pelt::bake::parse_config(pelt::bake::to_json(pelt::bake::default_config())), Backend::gpu),
              key);
    EXPECT_EQ(pelt::bake::bake_key(with("transfer.bands=5"), Backend::gpu), key);
    EXPECT_EQ(pelt::bake::bake_key(with("zh.candidates=512"), Backend::gpu), key);
}

TEST(BakeKey, EveryInputChangesTheKey) {
    std::set<std::string> keys{pelt::bake::bake_key(pelt::bake::default_config(), Backend::gpu),
                               pelt::bake::bake_key(pelt::bake::default_config(), Backend::cpu)};
    const std::vector<std::string> overrides{
        "volume.size=[32,32,8]",
        "volume.tile=2",
        "volume.height=0.75",
        "volume.planes=2",
        "hair.seed=2",
        "hair.coats.0.name=under",
        "hair.coats.0.count=1499",
        "hair.coats.1.radius=[0.01,0.021]",
        "hair.coats.1.length=[0.35,0.45]",
        "hair.coats.0.curl=[0,0.0300001]",
        "hair.tint.value_jitter=0.1",
        "hair.tint.hue_jitter=0",
        "hair.tint.root_value=0.8",
        "hair.tint.tip_value=1",
        "transfer.bands=4",
        "transfer.directions=513",
        "transfer.sampling=random",
        "transfer.seed=2",
        "transfer.extinction=31.5",
        "transfer.below=open",
        "transfer.min_transmittance=0",
        "transfer.max_distance=4",
        "zh.mode=paper",
        "zh.candidates=256",
    };
    for (const std::string& assignment : overrides) {
        EXPECT_TRUE(keys.insert(pelt::bake::bake_key(with(assignment), Backend::gpu)).second) << assignment;
    }
    // A float one ulp away.
    BakeConfig nudged = pelt::bake::default_config();
    nudged.transfer.extinction = std::nextafter(nudged.transfer.extinction, 100.0f);
    EXPECT_TRUE(keys.insert(pelt::bake::bake_key(nudged, Backend::gpu)).second);
}

TEST(BakeKey, TheVolumeIsPartOfTheKey) {
    BakeConfig config = with("volume.size=[4,4,2]");
    DensityVolume volume;
    volume.size = {4, 4, 2};
    volume.density.assign(32, 0.25f);
    const std::string none = pelt::bake::bake_key(config, Backend::cpu);
    const std::string key = pelt::bake::bake_key(config, Backend::cpu, &volume);
    EXPECT_NE(key, none);
    DensityVolume same = volume;
    EXPECT_EQ(pelt::bake::bake_key(config, Backend::cpu, &same), key);

    DensityVolume changed = volume;
    changed.density[17] = std::nextafter(0.25f, 1.0f);
    EXPECT_NE(pelt::bake::bake_key(config, Backend::cpu, &changed), key);
    // The same values in another shape.
    DensityVolume reshaped = volume;
    reshaped.size = {4, 2, 4};
    EXPECT_NE(pelt::bake::bake_key(config, Backend::cpu, &reshaped), key);
    EXPECT_NE(pelt::bake::bake_key(config, Backend::gpu, &volume), key);
}

class Cache : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
        dir_ = fs::temp_directory_path() /
               ("pelt-cache-" + std::string(info->name()) + "-" + std::to_string(stamp)) / "cache";
    }
    void TearDown() override {
        std::error_code ec;
        fs::remove_all(dir_.parent_path(), ec);
    }

    static void write(const fs::path& path, const std::vector<std::byte>& bytes) {
        std::ofstream stream(path, std::ios::binary | std::ios::trunc);
        stream.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    }

    fs::path dir_;
    const std::string key_ = sha256_hex("some bake");
    const std::vector<std::byte> entry_ = bytes_of(std::string(5000, 'e') + "entry");
};

TEST_F(Cache, StoreThenHit) {
    const BakeCache cache(dir_);
    EXPECT_TRUE(fs::is_directory(dir_));
    EXPECT_EQ(cache.lookup(key_).state, State::missing);
    cache.store(key_, entry_);
    EXPECT_EQ(cache.entry_path(key_), dir_ / (key_ + ".exr"));
    const CacheLookup found = cache.lookup(key_);
    ASSERT_EQ(found.state, State::hit) << found.problem;
    EXPECT_EQ(found.bytes, entry_);
    // sha256sum's format; no temporaries left beside the entry.
    EXPECT_EQ(pelt::read_file_bytes(cache.digest_path(key_)),
              bytes_of(sha256_hex(entry_) + "  " + key_ + ".exr\n"));
    EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 2);
}

TEST_F(Cache, DamageMakesTheEntryCorruptUntilStoredAgain) {
    const BakeCache cache(dir_);
    const auto expect_corrupt = [&](const char* what) {
        const CacheLookup found = cache.lookup(key_);
        EXPECT_EQ(found.state, State::corrupt) << what;
        EXPECT_TRUE(found.bytes.empty()) << what;
        EXPECT_NE(found.problem.find(cache.entry_path(key_).string()), std::string::npos) << found.problem;
        cache.store(key_, entry_);
        EXPECT_EQ(cache.lookup(key_).state, State::hit) << what;
    };
    cache.store(key_, entry_);

    std::vector<std::byte> flipped = entry_;
    flipped[1234] ^= std::byte{0x01};
    write(cache.entry_path(key_), flipped);
    expect_corrupt("a flipped bit");

    write(cache.entry_path(key_), std::vector<std::byte>(entry_.begin(), entry_.end() - 1));
    expect_corrupt("a truncated entry");

    write(cache.entry_path(key_), {});
    expect_corrupt("an empty entry");

    fs::remove(cache.digest_path(key_));
    expect_corrupt("no digest");

    write(cache.digest_path(key_), bytes_of("not a digest\n"));
    expect_corrupt("a garbled digest");

    write(cache.digest_path(key_), bytes_of(sha256_hex(entry_) + "  " + key_ + ".exr"));
    expect_corrupt("a digest line without its newline");

    fs::remove(cache.entry_path(key_));
    fs::create_directory(cache.entry_path(key_));
    EXPECT_EQ(cache.lookup(key_).state, State::corrupt) << "an entry that is a directory";
}

TEST_F(Cache, BakeEntriesRoundTrip) {
    const BakeCache cache(dir_);
    pelt::bake::BakeResult bake;
    bake.config = with("volume.size=[3,2,2]");
    bake.config.transfer.bands = 2;
    bake.config.transfer.direct_map = 0; // a hand-made bake without a map
    const uint64_t voxels = bake.config.voxel_count();
    for (uint64_t i = 0; i < voxels; ++i) {
        bake.density.push_back(float(i) / 7.0f);
    }
    bake.sh.assign(voxels * bake.config.coeff_count(), -0.375f);
    bake.lobes.assign(voxels * bake.config.lobe_floats(), 1.0f / 3.0f);
    for (uint64_t i = 0; i < voxels; ++i) {
        bake.tint.push_back(0.7f + float(i) / 9.0f);
        bake.tint.push_back(float(i) / 31.0f - 0.1f);
    }
    cache.store(key_, bake);

    pelt::bake::BakeResult loaded;
    const CacheLookup found = cache.load(key_, loaded);
    ASSERT_EQ(found.state, State::hit) << found.problem;
    EXPECT_EQ(found.bytes, pelt::read_file_bytes(cache.entry_path(key_)));
    EXPECT_EQ(pelt::bake::to_json(loaded.config), pelt::bake::to_json(bake.config));
    EXPECT_EQ(loaded.density, bake.density);
    EXPECT_EQ(loaded.sh, bake.sh);
    EXPECT_EQ(loaded.lobes, bake.lobes);
    EXPECT_EQ(loaded.tint, bake.tint);

    // Bytes that match their digest but are no bake file are corrupt for load, not an exception.
    cache.store(key_, entry_);
    EXPECT_EQ(cache.lookup(key_).state, State::hit);
    EXPECT_EQ(cache.load(key_, loaded).state, State::corrupt);
}

TEST_F(Cache, UnusableDirectoriesAndKeysAreErrors) {
    fs::create_directories(dir_.parent_path());
    write(dir_, entry_);
    try {
        const BakeCache cache(dir_);
        FAIL() << "a file accepted as a cache directory";
    } catch (const pelt::Error& e) {
        EXPECT_NE(std::string(e.what()).find(dir_.string()), std::string::npos) << e.what();
    }
    EXPECT_THROW(BakeCache(dir_ / "below"), pelt::Error);
    fs::remove(dir_);
    const BakeCache cache(dir_ / "nested" / "twice");
    EXPECT_TRUE(fs::is_directory(dir_ / "nested" / "twice"));
    EXPECT_THROW(cache.lookup("../" + key_.substr(3)), pelt::Error);
    EXPECT_THROW(cache.store(key_.substr(1), entry_), pelt::Error);
    EXPECT_THROW(cache.lookup(std::string(64, 'A')), pelt::Error);
}

// setenv/unsetenv for one test, restoring the variables it found.
class Environment {
public:
    ~Environment() {
        for (const auto& [name, value] : saved_) {
            if (value) {
                ::setenv(name.c_str(), value->c_str(), 1);
            } else {
                ::unsetenv(name.c_str());
            }
        }
    }
    void set(const std::string& name, const char* value) {
        if (saved_.count(name) == 0) {
            const char* old = std::getenv(name.c_str());
            saved_[name] = old ? std::optional<std::string>(old) : std::nullopt;
        }
        if (value) {
            ::setenv(name.c_str(), value, 1);
        } else {
            ::unsetenv(name.c_str());
        }
    }

private:
    std::map<std::string, std::optional<std::string>> saved_;
};

TEST(CacheDirectory, FirstSetVariableWins) {
    Environment env;
    env.set("PELT_CACHE_DIR", "/somewhere/pelt-cache");
    env.set("XDG_CACHE_HOME", "/xdg");
    env.set("HOME", "/home/someone");
    EXPECT_EQ(pelt::bake::default_cache_directory(), fs::path("/somewhere/pelt-cache"));
    env.set("PELT_CACHE_DIR", "");
    EXPECT_EQ(pelt::bake::default_cache_directory(), fs::path("/xdg/pelt"));
    env.set("PELT_CACHE_DIR", nullptr);
    EXPECT_EQ(pelt::bake::default_cache_directory(), fs::path("/xdg/pelt"));
    // The XDG base directory specification: an empty or relative XDG_CACHE_HOME is ignored.
    env.set("XDG_CACHE_HOME", "relative");
    EXPECT_EQ(pelt::bake::default_cache_directory(), fs::path("/home/someone/.cache/pelt"));
    env.set("XDG_CACHE_HOME", "");
    EXPECT_EQ(pelt::bake::default_cache_directory(), fs::path("/home/someone/.cache/pelt"));
    env.set("HOME", "");
    EXPECT_EQ(pelt::bake::default_cache_directory(), std::nullopt);
}

TEST(CacheFiles, WriteReplacesAtomicallyAndReportsFailures) {
    const fs::path dir =
        fs::temp_directory_path() /
        ("pelt-cache-files-" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
    fs::create_directories(dir);
    const fs::path file = dir / "out.bin";
    pelt::write_file_bytes(file, bytes_of("first"));
    pelt::write_file_bytes(file, bytes_of("second"));
    EXPECT_EQ(pelt::read_file_bytes(file), bytes_of("second"));
    fs::create_directory(dir / "taken");
    EXPECT_THROW(pelt::write_file_bytes(dir / "taken", bytes_of("x")), pelt::Error);
    EXPECT_THROW(pelt::write_file_bytes(dir / "missing" / "x", bytes_of("x")), pelt::Error);
    EXPECT_THROW(pelt::read_file_bytes(dir / "nothing"), pelt::Error);
    // Only the two names the test made: no temporaries.
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2);
    fs::remove_all(dir);
}

} // namespace
