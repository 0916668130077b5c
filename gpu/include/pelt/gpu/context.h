#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "pelt/gpu/handle.h"

namespace pelt::gpu {

struct ContextOptions {
    // Enable VK_LAYER_KHRONOS_validation and collect its messages (warnings and errors).
    bool validation = false;
    // With validation: also the synchronization validation (hazards between commands).
    bool synchronization_validation = false;
    // Part of the device name to pick (case-insensitive). Empty: the PELT_DEVICE environment variable,
    // and without it the best device by type: discrete > integrated > virtual > CPU.
    std::string device_filter;
    std::string application_name = "pelt";

    // For presenting (a window): instance extensions enabled besides Pelt's own, e.g. what
    // glfwGetRequiredInstanceExtensions returns, and device extensions enabled besides
    // VK_KHR_push_descriptor, e.g. VK_KHR_swapchain. A device lacking one of the device extensions is not
    // usable; a missing instance extension fails vkCreateInstance (naming it). The strings must outlive
    // create().
    std::vector<const char*> instance_extensions;
    std::vector<const char*> device_extensions;
    // When set, only queue families it accepts are used (e.g. those that can present to the window:
    // glfwGetPhysicalDevicePresentationSupport), and a device with none is not usable. It is called during
    // create(), with the new instance, for every candidate device and every family that create() would
    // otherwise consider (graphics and compute first, then compute only). Unset: any family.
    std::function<bool(VkInstance, VkPhysicalDevice, uint32_t queue_family)> queue_family_filter;
};

// A host application's Vulkan objects, for embedding: Pelt uses them and destroys none of them. The
// device must have been created with Vulkan 1.3, synchronization2 and VK_KHR_push_descriptor.
struct HostHandles {
    VkInstance instance = VK_NULL_HANDLE;
    VkPhysicalDevice physical_device = VK_NULL_HANDLE;
    VkDevice device = VK_NULL_HANDLE;
    VkQueue queue = VK_NULL_HANDLE;
    uint32_t queue_family = 0;
    // Optional device features the host enabled, which Pelt then uses (gpu::PassCounters).
    bool pipeline_statistics_query = false;
    bool occlusion_query_precise = false;
};

// The instance, device and queue Pelt works with: either its own (create) or a host's (wrap). Not
// copyable or movable: everything made from it keeps a reference.
class Context {
public:
    static std::unique_ptr<Context> create(const ContextOptions& options = {});
    static std::unique_ptr<Context> wrap(const HostHandles& host);
    ~Context();
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;

    VkInstance instance() const { return instance_; }
    VkPhysicalDevice physical_device() const { return physical_device_; }
    VkDevice device() const { return device_; }
    VkQueue queue() const { return queue_; }
    uint32_t queue_family() const { return queue_family_; }
    const VkPhysicalDeviceProperties& properties() const { return properties_; }
    std::string device_name() const { return properties_.deviceName; }
    bool owns_device() const { return owned_; }

    // Nanoseconds per timestamp tick; 0 when the queue has no timestamps.
    double timestamp_period_ns() const { return timestamp_period_ns_; }
    // Whether the device was created with these features (create() enables them where the device has
    // them; wrap() takes the host's word in HostHandles).
    bool pipeline_statistics_query() const { return pipeline_statistics_query_; }
    bool occlusion_query_precise() const { return occlusion_query_precise_; }

    uint32_t find_memory_type(uint32_t type_bits, VkMemoryPropertyFlags required,
                              VkMemoryPropertyFlags preferred = 0) const;

    // Names an object for debuggers and validation messages (no-op without VK_EXT_debug_utils).
    void set_name(VkObjectType type, uint64_t handle, const char* name) const;
    template <typename T>
    void set_name(T handle, const char* name) const {
        set_name(OwnedTraits<T>::object_type, uint64_t(handle), name);
    }

    // Records commands with `record`, submits them to the queue and waits for completion.
    void submit_and_wait(const std::function<void(VkCommandBuffer)>& record) const;

    // Validation messages (severity warning or error) received so far, oldest first. Those of the
    // destructor itself (an object never destroyed: VUID-vkDestroyDevice-device-00378) come after any
    // caller could look, so the destructor writes them to stderr.
    std::vector<std::string> validation_messages() const;
    bool validation_enabled() const { return validation_; }

    PFN_vkCmdPushDescriptorSetKHR cmd_push_descriptor_set = nullptr;

private:
    Context() = default;
    // The steps of create(), in order.
    void create_instance(const ContextOptions& options);
    void pick_physical_device(const ContextOptions& options);
    void create_device(const ContextOptions& options);
    void init_device_functions();
    static VKAPI_ATTR VkBool32 VKAPI_CALL debug_callback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                         VkDebugUtilsMessageTypeFlagsEXT types,
                                                         const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                         void* user);

    bool owned_ = false;
    bool validation_ = false;
    VkInstance instance_ = VK_NULL_HANDLE;
    VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
    VkPhysicalDevice physical_device_ = VK_NULL_HANDLE;
    VkDevice device_ = VK_NULL_HANDLE;
    VkQueue queue_ = VK_NULL_HANDLE;
    uint32_t queue_family_ = 0;
    VkPhysicalDeviceProperties properties_{};
    VkPhysicalDeviceMemoryProperties memory_properties_{};
    double timestamp_period_ns_ = 0.0;
    bool pipeline_statistics_query_ = false;
    bool occlusion_query_precise_ = false;
    Owned<VkCommandPool> command_pool_; // reset explicitly before the device is destroyed
    PFN_vkSetDebugUtilsObjectNameEXT set_object_name_ = nullptr;

    mutable std::mutex submit_mutex_;   // guards the command pool
    mutable std::mutex messages_mutex_; // guards messages_ (the callback may run inside a submit)
    std::vector<std::string> messages_;
};

} // namespace pelt::gpu
