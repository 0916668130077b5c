// ContextOptions' presentation hooks (gpu/include/pelt/gpu/context.h), which pelt-viewer uses for
// its window: extra instance and device extensions and the queue family filter.
#include <set>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "pelt/core/error.h"
#include "pelt/gpu/context.h"

namespace {

std::string creation_error(const pelt::gpu::ContextOptions& options) {
    try {
        pelt::gpu::Context::create(options);
    } catch (const pelt::Error& e) {
        return e.what();
    }
    return "";
}

TEST(ContextOptions, QueueFamilyFilterPicksTheFamily) {
    std::set<std::pair<VkPhysicalDevice, uint32_t>> asked;
    pelt::gpu::ContextOptions options;
    options.queue_family_filter = [&](VkInstance instance, VkPhysicalDevice device, uint32_t family) {
        EXPECT_NE(instance, VK_NULL_HANDLE);
        asked.insert({device, family});
        return true;
    };
    const auto ctx = pelt::gpu::Context::create(options);
    EXPECT_TRUE(asked.count({ctx->physical_device(), ctx->queue_family()}));
}

TEST(ContextOptions, FilterRejectingEveryFamilyLeavesNoDevice) {
    pelt::gpu::ContextOptions options;
    options.queue_family_filter = [](VkInstance, VkPhysicalDevice, uint32_t) { return false; };
    const std::string error = creation_error(options);
    EXPECT_NE(error.find("no usable Vulkan device"), std::string::npos) << error;
    EXPECT_NE(error.find("queue family filter"), std::string::npos) << error;
}

TEST(ContextOptions, MissingExtensionsAreNamed) {
    pelt::gpu::ContextOptions device_options;
    device_options.device_extensions = {"VK_PELT_no_such_device_extension"};
    const std::string device_error = creation_error(device_options);
    EXPECT_NE(device_error.find("VK_PELT_no_such_device_extension"), std::string::npos) << device_error;

    pelt::gpu::ContextOptions instance_options;
    instance_options.instance_extensions = {"VK_PELT_no_such_instance_extension"};
    const std::string instance_error = creation_error(instance_options);
    EXPECT_NE(instance_error.find("VK_PELT_no_such_instance_extension"), std::string::npos) << instance_error;
}

TEST(ContextOptions, SwapchainExtensionIsEnabled) {
    pelt::gpu::ContextOptions options;
    options.instance_extensions = {VK_KHR_SURFACE_EXTENSION_NAME};
    options.device_extensions = {VK_KHR_SWAPCHAIN_EXTENSION_NAME, VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME};
    const auto ctx = pelt::gpu::Context::create(options);
    // A device function of an enabled extension resolves; one of a disabled extension would not.
    EXPECT_NE(vkGetDeviceProcAddr(ctx->device(), "vkCreateSwapchainKHR"), nullptr);
}

} // namespace
