#pragma once

#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "pelt/gpu/context.h"

namespace pelt::test {

// One Vulkan context per test binary, with the validation layer and synchronization validation on.
// Every test checks afterwards that validation reported nothing: any message fails the test.
class VulkanTest : public ::testing::Test {
public:
    static void SetUpTestSuite() {
        if (!context_) {
            gpu::ContextOptions options;
            options.validation = true;
            options.synchronization_validation = true;
            options.application_name = "pelt-tests";
            context_ = gpu::Context::create(options);
        }
    }
    static void TearDownTestSuite() {}

protected:
    void SetUp() override { message_count_ = context_->validation_messages().size(); }
    void TearDown() override {
        const auto messages = context_->validation_messages();
        for (size_t i = message_count_; i < messages.size(); ++i) {
            ADD_FAILURE() << messages[i];
        }
    }
    static const gpu::Context& ctx() { return *context_; }

private:
    static inline std::unique_ptr<gpu::Context> context_;
    size_t message_count_ = 0;
};

} // namespace pelt::test
