#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "pelt/core/error.h"
#include "pelt/gpu/buffer.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

using ContextTest = VulkanTest;

TEST_F(ContextTest, CreatesADeviceWithTimestamps) {
    EXPECT_FALSE(ctx().device_name().empty());
    EXPECT_GE(ctx().properties().apiVersion, uint32_t(VK_API_VERSION_1_3));
    EXPECT_TRUE(ctx().validation_enabled());
    EXPECT_GT(ctx().timestamp_period_ns(), 0.0);
}

TEST_F(ContextTest, StorageBufferRoundTrip) {
    std::vector<float> values(1000);
    for (size_t i = 0; i < values.size(); ++i) {
        values[i] = float(i) * 0.5f - 3.0f;
    }
    const gpu::Buffer buffer =
        gpu::create_storage_buffer(ctx(), std::as_bytes(std::span(values)), "roundtrip");
    std::vector<float> back(values.size());
    gpu::read_storage_buffer(ctx(), buffer, std::as_writable_bytes(std::span(back)));
    EXPECT_EQ(back, values);
}

TEST(ContextSelection, UnknownDeviceFilterIsAClearError) {
    gpu::ContextOptions options;
    options.device_filter = "no-such-device-xyz";
    try {
        gpu::Context::create(options);
        FAIL() << "expected an error";
    } catch (const Error& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("no usable Vulkan device"), std::string::npos) << what;
        EXPECT_NE(what.find("no-such-device-xyz"), std::string::npos) << what;
    }
}

TEST(ContextSelection, WrapsHostHandlesWithoutOwningThem) {
    gpu::ContextOptions options;
    options.validation = true;
    const auto owner = gpu::Context::create(options);
    gpu::HostHandles host{owner->instance(), owner->physical_device(), owner->device(), owner->queue(),
                          owner->queue_family()};
    {
        const auto guest = gpu::Context::wrap(host);
        EXPECT_FALSE(guest->owns_device());
        std::vector<uint32_t> values{1, 2, 3};
        const gpu::Buffer buffer =
            gpu::create_storage_buffer(*guest, std::as_bytes(std::span(values)), "guest");
        std::vector<uint32_t> back(3);
        gpu::read_storage_buffer(*guest, buffer, std::as_writable_bytes(std::span(back)));
        EXPECT_EQ(back, values);
    }
    // The owner's device still works after the guest is gone.
    std::vector<uint32_t> values{4, 5};
    const gpu::Buffer buffer = gpu::create_storage_buffer(*owner, std::as_bytes(std::span(values)), "owner");
    std::vector<uint32_t> back(2);
    gpu::read_storage_buffer(*owner, buffer, std::as_writable_bytes(std::span(back)));
    EXPECT_EQ(back, values);
    EXPECT_TRUE(owner->validation_messages().empty());
}

// The layer reports an object never destroyed when the device is destroyed, after anyone could read
// validation_messages(): the destructor writes it to stderr instead of dropping it. (It used to vanish, and
// the asan preset's leak suppressions for the driver rely on such leaks being reported.)
TEST(ContextTeardown, AnObjectNeverDestroyedIsReportedOnStderr) {
    gpu::ContextOptions options;
    options.validation = true;
    std::unique_ptr<gpu::Context> ctx = gpu::Context::create(options);
    VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    info.size = 256;
    info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    VkBuffer never_destroyed = VK_NULL_HANDLE;
    ASSERT_EQ(vkCreateBuffer(ctx->device(), &info, nullptr, &never_destroyed), VK_SUCCESS);
    EXPECT_TRUE(ctx->validation_messages().empty());
    ::testing::internal::CaptureStderr();
    ctx.reset();
    const std::string err = ::testing::internal::GetCapturedStderr();
    EXPECT_NE(err.find("pelt: at teardown: validation error"), std::string::npos) << err;
    EXPECT_NE(err.find("VUID-vkDestroyDevice-device-00378"), std::string::npos) << err;
}

// A clean teardown prints nothing.
TEST(ContextTeardown, NothingIsPrintedWhenEverythingWasDestroyed) {
    gpu::ContextOptions options;
    options.validation = true;
    std::unique_ptr<gpu::Context> ctx = gpu::Context::create(options);
    {
        std::vector<uint32_t> values{1, 2};
        const gpu::Buffer buffer = gpu::create_storage_buffer(*ctx, std::as_bytes(std::span(values)), "t");
    }
    ::testing::internal::CaptureStderr();
    ctx.reset();
    EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

} // namespace
} // namespace pelt::test
