#pragma once

// Owned<T>: the one owning type for every Vulkan object Pelt creates below the context. It holds the
// handle and its parent (the VkDevice, or the VkInstance for a surface), not a Context, so it moves;
// it destroys the handle exactly once. Classes that own several objects hold one Owned per object and
// need no destructor or move code of their own; members are destroyed in reverse order of declaration,
// so declare an object after what it depends on (memory before the buffer bound to it).

#include <utility>

#include <vulkan/vulkan.h>

#include "pelt/gpu/check.h"

namespace pelt::gpu {

// Non-dispatchable handles are distinct pointer types only on 64-bit targets; Owned tells them apart by
// type.
static_assert(sizeof(void*) == 8, "pelt::gpu::Owned needs 64-bit targets (distinct handle types)");

// How an object of type T is destroyed (its parent's type and the call) and named (its VkObjectType).
template <typename T>
struct OwnedTraits;

#define PELT_GPU_OWNED(Type, ParentType, destroy_call, type_enum)                                            \
    template <>                                                                                              \
    struct OwnedTraits<Type> {                                                                               \
        using Parent = ParentType;                                                                           \
        static constexpr VkObjectType object_type = type_enum;                                               \
        static void destroy(Parent parent, Type handle) noexcept { destroy_call(parent, handle, nullptr); }  \
    }
PELT_GPU_OWNED(VkBuffer, VkDevice, vkDestroyBuffer, VK_OBJECT_TYPE_BUFFER);
PELT_GPU_OWNED(VkBufferView, VkDevice, vkDestroyBufferView, VK_OBJECT_TYPE_BUFFER_VIEW);
PELT_GPU_OWNED(VkCommandPool, VkDevice, vkDestroyCommandPool, VK_OBJECT_TYPE_COMMAND_POOL);
PELT_GPU_OWNED(VkDescriptorSetLayout, VkDevice, vkDestroyDescriptorSetLayout,
               VK_OBJECT_TYPE_DESCRIPTOR_SET_LAYOUT);
PELT_GPU_OWNED(VkDeviceMemory, VkDevice, vkFreeMemory, VK_OBJECT_TYPE_DEVICE_MEMORY); // unmaps implicitly
PELT_GPU_OWNED(VkFence, VkDevice, vkDestroyFence, VK_OBJECT_TYPE_FENCE);
PELT_GPU_OWNED(VkImage, VkDevice, vkDestroyImage, VK_OBJECT_TYPE_IMAGE);
PELT_GPU_OWNED(VkImageView, VkDevice, vkDestroyImageView, VK_OBJECT_TYPE_IMAGE_VIEW);
PELT_GPU_OWNED(VkPipeline, VkDevice, vkDestroyPipeline, VK_OBJECT_TYPE_PIPELINE);
PELT_GPU_OWNED(VkPipelineLayout, VkDevice, vkDestroyPipelineLayout, VK_OBJECT_TYPE_PIPELINE_LAYOUT);
PELT_GPU_OWNED(VkQueryPool, VkDevice, vkDestroyQueryPool, VK_OBJECT_TYPE_QUERY_POOL);
PELT_GPU_OWNED(VkSampler, VkDevice, vkDestroySampler, VK_OBJECT_TYPE_SAMPLER);
PELT_GPU_OWNED(VkSemaphore, VkDevice, vkDestroySemaphore, VK_OBJECT_TYPE_SEMAPHORE);
PELT_GPU_OWNED(VkShaderModule, VkDevice, vkDestroyShaderModule, VK_OBJECT_TYPE_SHADER_MODULE);
PELT_GPU_OWNED(VkSwapchainKHR, VkDevice, vkDestroySwapchainKHR, VK_OBJECT_TYPE_SWAPCHAIN_KHR);
PELT_GPU_OWNED(VkSurfaceKHR, VkInstance, vkDestroySurfaceKHR, VK_OBJECT_TYPE_SURFACE_KHR);
#undef PELT_GPU_OWNED

template <typename T>
class Owned {
public:
    using Parent = typename OwnedTraits<T>::Parent;

    Owned() = default;
    // Takes ownership of `handle` (VK_NULL_HANDLE: empty).
    Owned(Parent parent, T handle) noexcept : parent_(parent), handle_(handle) {}
    ~Owned() { reset(); }
    Owned(Owned&& other) noexcept
        : parent_(other.parent_), handle_(std::exchange(other.handle_, VK_NULL_HANDLE)) {}
    Owned& operator=(Owned&& other) noexcept {
        if (this != &other) {
            reset();
            parent_ = other.parent_;
            handle_ = std::exchange(other.handle_, VK_NULL_HANDLE);
        }
        return *this;
    }
    Owned(const Owned&) = delete;
    Owned& operator=(const Owned&) = delete;

    T get() const { return handle_; }
    // For calls that take an array of handles (one here).
    const T* address() const { return &handle_; }
    Parent parent() const { return parent_; }
    explicit operator bool() const { return handle_ != VK_NULL_HANDLE; }

    // Destroys the object now (nothing when empty).
    void reset() noexcept {
        if (handle_ != VK_NULL_HANDLE) {
            OwnedTraits<T>::destroy(parent_, handle_);
            handle_ = VK_NULL_HANDLE;
        }
    }

private:
    Parent parent_ = VK_NULL_HANDLE;
    T handle_ = VK_NULL_HANDLE;
};

// The caller's file and line, from the builtins std::source_location is made of (clang 14 with libstdc++ 12,
// the fuzz build's compiler, has no std::source_location).
struct CallSite {
    const char* file;
    int line;
    static constexpr CallSite current(const char* file = __builtin_FILE(), int line = __builtin_LINE()) {
        return {file, line};
    }
};

// Calls create(parent, &info, nullptr, &handle) and owns the result; a failure throws pelt::Error naming
// `call` and the caller's file and line (as PELT_VK_CHECK does). Vulkan leaves the output undefined on
// failure, so nothing is owned then.
template <typename Parent, typename Info, typename T>
Owned<T> create_owned(VkResult (*create)(Parent, const Info*, const VkAllocationCallbacks*, T*),
                      Parent parent, const Info& info, const char* call,
                      CallSite where = CallSite::current()) {
    T handle = VK_NULL_HANDLE;
    const VkResult result = create(parent, &info, nullptr, &handle);
    if (result != VK_SUCCESS) {
        throw_vulkan_error(result, call, where.file, where.line);
    }
    return Owned<T>(parent, handle);
}

} // namespace pelt::gpu
