#include "pelt/gpu/context.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "pelt/gpu/check.h"

namespace pelt::gpu {
namespace {

constexpr const char* validation_layer = "VK_LAYER_KHRONOS_validation";

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

const char* type_name(VkPhysicalDeviceType type) {
    switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
        return "discrete";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
        return "integrated";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
        return "virtual";
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
        return "cpu";
    default:
        return "other";
    }
}

int type_rank(VkPhysicalDeviceType type) {
    switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
        return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
        return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
        return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
        return 1;
    default:
        return 0;
    }
}

bool has_layer(const char* name) {
    uint32_t count = 0;
    vkEnumerateInstanceLayerProperties(&count, nullptr);
    std::vector<VkLayerProperties> layers(count);
    vkEnumerateInstanceLayerProperties(&count, layers.data());
    return std::any_of(layers.begin(), layers.end(),
                       [&](const VkLayerProperties& l) { return std::strcmp(l.layerName, name) == 0; });
}

bool has_device_extension(VkPhysicalDevice device, const char* name) {
    uint32_t count = 0;
    vkEnumerateDeviceExtensionProperties(device, nullptr, &count, nullptr);
    std::vector<VkExtensionProperties> extensions(count);
    vkEnumerateDeviceExtensionProperties(device, nullptr, &count, extensions.data());
    return std::any_of(extensions.begin(), extensions.end(), [&](const VkExtensionProperties& e) {
        return std::strcmp(e.extensionName, name) == 0;
    });
}

// The queue family Pelt uses: graphics and compute if there is one (the renderer needs both), else
// compute only; with a filter, only families it accepts. Returns UINT32_MAX when there is none.
uint32_t pick_queue_family(VkInstance instance, VkPhysicalDevice device,
                           const std::function<bool(VkInstance, VkPhysicalDevice, uint32_t)>& filter) {
    uint32_t count = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(device, &count, nullptr);
    std::vector<VkQueueFamilyProperties> families(count);
    vkGetPhysicalDeviceQueueFamilyProperties(device, &count, families.data());
    for (uint32_t i = 0; i < count; ++i) {
        const VkQueueFlags flags = families[i].queueFlags;
        if ((flags & VK_QUEUE_GRAPHICS_BIT) && (flags & VK_QUEUE_COMPUTE_BIT) &&
            (!filter || filter(instance, device, i))) {
            return i;
        }
    }
    for (uint32_t i = 0; i < count; ++i) {
        if ((families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) && (!filter || filter(instance, device, i))) {
            return i;
        }
    }
    return UINT32_MAX;
}

} // namespace

VkBool32 VKAPI_CALL Context::debug_callback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                            VkDebugUtilsMessageTypeFlagsEXT,
                                            const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
    auto* self = static_cast<Context*>(user);
    const char* level = (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) ? "error" : "warning";
    std::string message = std::string("validation ") + level + ": " + (data->pMessage ? data->pMessage : "");
    std::lock_guard lock(self->messages_mutex_);
    self->messages_.push_back(std::move(message));
    return VK_FALSE;
}

namespace {

void require_loader_1_3() {
    uint32_t loader_version = VK_API_VERSION_1_0;
    vkEnumerateInstanceVersion(&loader_version);
    if (loader_version < VK_API_VERSION_1_3) {
        throw Error("vulkan: the Vulkan loader supports version " +
                    std::to_string(VK_API_VERSION_MAJOR(loader_version)) + "." +
                    std::to_string(VK_API_VERSION_MINOR(loader_version)) + "; Pelt needs 1.3");
    }
}

// `names` with each of `extra` appended once.
std::vector<const char*> with_unique(std::vector<const char*> names, const std::vector<const char*>& extra) {
    for (const char* name : extra) {
        if (std::none_of(names.begin(), names.end(),
                         [&](const char* e) { return std::strcmp(e, name) == 0; })) {
            names.push_back(name);
        }
    }
    return names;
}

// Why `device` cannot be used under `options` and `filter`, or empty when it can; sets *family.
std::string device_unusable(VkInstance instance, VkPhysicalDevice device,
                            const VkPhysicalDeviceProperties& props, const ContextOptions& options,
                            const std::string& filter, uint32_t* family) {
    if (!filter.empty() && lower(props.deviceName).find(lower(filter)) == std::string::npos) {
        return "does not match PELT_DEVICE / device filter '" + filter + "'";
    }
    if (props.apiVersion < VK_API_VERSION_1_3) {
        return "needs Vulkan 1.3";
    }
    *family = pick_queue_family(instance, device, options.queue_family_filter);
    if (*family == UINT32_MAX) {
        return options.queue_family_filter ? "no compute queue accepted by the queue family filter"
                                           : "no compute queue";
    }
    if (!has_device_extension(device, VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME)) {
        return std::string("no ") + VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME;
    }
    const auto missing = std::find_if(options.device_extensions.begin(), options.device_extensions.end(),
                                      [&](const char* name) { return !has_device_extension(device, name); });
    if (missing != options.device_extensions.end()) {
        return std::string("no ") + *missing;
    }
    return {};
}

} // namespace

std::unique_ptr<Context> Context::create(const ContextOptions& options) {
    require_loader_1_3();
    std::unique_ptr<Context> ctx(new Context());
    ctx->owned_ = true;
    ctx->create_instance(options);
    ctx->pick_physical_device(options);
    ctx->create_device(options);
    ctx->init_device_functions();
    return ctx;
}

void Context::create_instance(const ContextOptions& options) {
    std::vector<const char*> layers;
    std::vector<const char*> extensions;
    if (options.validation) {
        if (!has_layer(validation_layer)) {
            throw Error("vulkan: validation was requested but VK_LAYER_KHRONOS_validation is not installed "
                        "(Debian package vulkan-validationlayers)");
        }
        layers.push_back(validation_layer);
        extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
        extensions.push_back(VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME);
        validation_ = true;
    }
    extensions = with_unique(std::move(extensions), options.instance_extensions);

    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = options.application_name.c_str();
    app.pEngineName = "pelt";
    app.apiVersion = VK_API_VERSION_1_3;

    VkDebugUtilsMessengerCreateInfoEXT messenger_info{
        VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    messenger_info.messageSeverity =
        VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    messenger_info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                                 VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                                 VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    messenger_info.pfnUserCallback = &Context::debug_callback;
    messenger_info.pUserData = this;

    const VkValidationFeatureEnableEXT sync_feature =
        VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT;
    VkValidationFeaturesEXT features{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
    features.enabledValidationFeatureCount = 1;
    features.pEnabledValidationFeatures = &sync_feature;
    if (options.synchronization_validation) {
        messenger_info.pNext = &features;
    }

    VkInstanceCreateInfo instance_info{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    instance_info.pApplicationInfo = &app;
    instance_info.enabledLayerCount = uint32_t(layers.size());
    instance_info.ppEnabledLayerNames = layers.data();
    instance_info.enabledExtensionCount = uint32_t(extensions.size());
    instance_info.ppEnabledExtensionNames = extensions.data();
    if (validation_) {
        instance_info.pNext = &messenger_info; // also reports during vkCreateInstance / vkDestroyInstance
    }
    const VkResult instance_result = vkCreateInstance(&instance_info, nullptr, &instance_);
    if (instance_result == VK_ERROR_INCOMPATIBLE_DRIVER) {
        throw Error(
            "vulkan: no Vulkan driver found (vkCreateInstance: VK_ERROR_INCOMPATIBLE_DRIVER); install a "
            "driver, e.g. Mesa's lavapipe (Debian package mesa-vulkan-drivers)");
    }
    if (instance_result == VK_ERROR_EXTENSION_NOT_PRESENT) {
        std::string names;
        for (const char* name : extensions) {
            names += std::string(names.empty() ? "" : ", ") + name;
        }
        throw Error(
            "vulkan: vkCreateInstance: VK_ERROR_EXTENSION_NOT_PRESENT (requested instance extensions: " +
            names + ")");
    }
    PELT_VK_CHECK(instance_result);

    if (validation_) {
        messenger_info.pNext = nullptr;
        auto create_messenger = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
        PELT_VK_CHECK(create_messenger(instance_, &messenger_info, nullptr, &messenger_));
    }
}

void Context::pick_physical_device(const ContextOptions& options) {
    // The filter first, then the best type.
    std::string filter = options.device_filter;
    if (filter.empty()) {
        if (const char* env = std::getenv("PELT_DEVICE")) {
            filter = env;
        }
    }
    uint32_t device_count = 0;
    PELT_VK_CHECK(vkEnumeratePhysicalDevices(instance_, &device_count, nullptr));
    std::vector<VkPhysicalDevice> devices(device_count);
    PELT_VK_CHECK(vkEnumeratePhysicalDevices(instance_, &device_count, devices.data()));

    std::ostringstream tried;
    int best_rank = -1;
    for (VkPhysicalDevice device : devices) {
        VkPhysicalDeviceProperties props;
        vkGetPhysicalDeviceProperties(device, &props);
        tried << "\n  " << props.deviceName << " (" << type_name(props.deviceType) << ", Vulkan "
              << VK_API_VERSION_MAJOR(props.apiVersion) << "." << VK_API_VERSION_MINOR(props.apiVersion)
              << "): ";
        uint32_t family = 0;
        const std::string why = device_unusable(instance_, device, props, options, filter, &family);
        tried << (why.empty() ? "usable" : why);
        if (why.empty() && type_rank(props.deviceType) > best_rank) {
            physical_device_ = device;
            best_rank = type_rank(props.deviceType);
            queue_family_ = family;
        }
    }
    if (physical_device_ == VK_NULL_HANDLE) {
        throw Error("vulkan: no usable Vulkan device; found " + std::to_string(device_count) +
                    " device(s):" + (device_count ? tried.str() : std::string(" none")));
    }
}

void Context::create_device(const ContextOptions& options) {
    const float priority = 1.0f;
    VkDeviceQueueCreateInfo queue_info{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    queue_info.queueFamilyIndex = queue_family_;
    queue_info.queueCount = 1;
    queue_info.pQueuePriorities = &priority;

    VkPhysicalDeviceVulkan13Features features13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
    features13.synchronization2 = VK_TRUE;
    features13.dynamicRendering = VK_TRUE;
    VkPhysicalDeviceFeatures2 features2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    features2.pNext = &features13;
    // Optional: the queries of gpu::PassCounters, where the device has them.
    VkPhysicalDeviceFeatures supported{};
    vkGetPhysicalDeviceFeatures(physical_device_, &supported);
    features2.features.pipelineStatisticsQuery = supported.pipelineStatisticsQuery;
    features2.features.occlusionQueryPrecise = supported.occlusionQueryPrecise;
    pipeline_statistics_query_ = supported.pipelineStatisticsQuery == VK_TRUE;
    occlusion_query_precise_ = supported.occlusionQueryPrecise == VK_TRUE;

    const std::vector<const char*> device_extensions =
        with_unique({VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME}, options.device_extensions);
    VkDeviceCreateInfo device_info{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    device_info.pNext = &features2;
    device_info.queueCreateInfoCount = 1;
    device_info.pQueueCreateInfos = &queue_info;
    device_info.enabledExtensionCount = uint32_t(device_extensions.size());
    device_info.ppEnabledExtensionNames = device_extensions.data();
    PELT_VK_CHECK(vkCreateDevice(physical_device_, &device_info, nullptr, &device_));
    vkGetDeviceQueue(device_, queue_family_, 0, &queue_);
}

std::unique_ptr<Context> Context::wrap(const HostHandles& host) {
    if (!host.instance || !host.physical_device || !host.device || !host.queue) {
        throw Error("vulkan: Context::wrap needs the host's instance, physical device, device and queue");
    }
    std::unique_ptr<Context> ctx(new Context());
    ctx->owned_ = false;
    ctx->instance_ = host.instance;
    ctx->physical_device_ = host.physical_device;
    ctx->device_ = host.device;
    ctx->queue_ = host.queue;
    ctx->queue_family_ = host.queue_family;
    ctx->pipeline_statistics_query_ = host.pipeline_statistics_query;
    ctx->occlusion_query_precise_ = host.occlusion_query_precise;
    ctx->init_device_functions();
    return ctx;
}

void Context::init_device_functions() {
    vkGetPhysicalDeviceProperties(physical_device_, &properties_);
    vkGetPhysicalDeviceMemoryProperties(physical_device_, &memory_properties_);

    uint32_t count = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(physical_device_, &count, nullptr);
    std::vector<VkQueueFamilyProperties> families(count);
    vkGetPhysicalDeviceQueueFamilyProperties(physical_device_, &count, families.data());
    if (queue_family_ < count && families[queue_family_].timestampValidBits > 0) {
        timestamp_period_ns_ = properties_.limits.timestampPeriod;
    }

    cmd_push_descriptor_set = reinterpret_cast<PFN_vkCmdPushDescriptorSetKHR>(
        vkGetDeviceProcAddr(device_, "vkCmdPushDescriptorSetKHR"));
    if (!cmd_push_descriptor_set) {
        throw Error(
            "vulkan: the device has no vkCmdPushDescriptorSetKHR (VK_KHR_push_descriptor not enabled)");
    }
    set_object_name_ = reinterpret_cast<PFN_vkSetDebugUtilsObjectNameEXT>(
        vkGetInstanceProcAddr(instance_, "vkSetDebugUtilsObjectNameEXT"));

    VkCommandPoolCreateInfo pool_info{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pool_info.flags = VK_COMMAND_POOL_CREATE_TRANSIENT_BIT;
    pool_info.queueFamilyIndex = queue_family_;
    command_pool_ = create_owned(vkCreateCommandPool, device_, pool_info, "vkCreateCommandPool");
}

Context::~Context() {
    const size_t reported = validation_messages().size();
    if (device_) {
        vkDeviceWaitIdle(device_);
        command_pool_.reset(); // before the device, which a member's destructor would run after
    }
    if (owned_) {
        if (device_) {
            vkDestroyDevice(device_, nullptr);
        }
        if (messenger_) {
            auto destroy_messenger = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
                vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
            destroy_messenger(instance_, messenger_, nullptr);
        }
        if (instance_) {
            vkDestroyInstance(instance_, nullptr); // still reported: the messenger is in the create info
        }
    }
    // A destructor cannot fail: the teardown's messages are printed, not dropped.
    for (size_t i = reported; i < messages_.size(); ++i) {
        std::fprintf(stderr, "pelt: at teardown: %s\n", messages_[i].c_str());
    }
}

uint32_t Context::find_memory_type(uint32_t type_bits, VkMemoryPropertyFlags required,
                                   VkMemoryPropertyFlags preferred) const {
    uint32_t fallback = UINT32_MAX;
    for (uint32_t i = 0; i < memory_properties_.memoryTypeCount; ++i) {
        const VkMemoryPropertyFlags flags = memory_properties_.memoryTypes[i].propertyFlags;
        if (!(type_bits & (1u << i)) || (flags & required) != required) {
            continue;
        }
        if ((flags & preferred) == preferred) {
            return i;
        }
        if (fallback == UINT32_MAX) {
            fallback = i;
        }
    }
    if (fallback == UINT32_MAX) {
        throw Error("vulkan: no memory type with properties 0x" + std::to_string(required) + " on " +
                    device_name());
    }
    return fallback;
}

void Context::set_name(VkObjectType type, uint64_t handle, const char* name) const {
    if (!set_object_name_ || !name) {
        return;
    }
    VkDebugUtilsObjectNameInfoEXT info{VK_STRUCTURE_TYPE_DEBUG_UTILS_OBJECT_NAME_INFO_EXT};
    info.objectType = type;
    info.objectHandle = handle;
    info.pObjectName = name;
    set_object_name_(device_, &info);
}

void Context::submit_and_wait(const std::function<void(VkCommandBuffer)>& record) const {
    std::lock_guard lock(submit_mutex_);
    VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    alloc.commandPool = command_pool_.get();
    alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    alloc.commandBufferCount = 1;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    PELT_VK_CHECK(vkAllocateCommandBuffers(device_, &alloc, &cmd));
    // Command buffers are not objects of their own (the pool frees them); this one goes back on every exit.
    struct FreeCommandBuffer {
        VkDevice device;
        VkCommandPool pool;
        VkCommandBuffer cmd;
        ~FreeCommandBuffer() { vkFreeCommandBuffers(device, pool, 1, &cmd); }
    } free_cmd{device_, command_pool_.get(), cmd};

    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    PELT_VK_CHECK(vkBeginCommandBuffer(cmd, &begin));
    record(cmd);
    PELT_VK_CHECK(vkEndCommandBuffer(cmd));

    const VkFenceCreateInfo fence_info{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    const Owned<VkFence> fence = create_owned(vkCreateFence, device_, fence_info, "vkCreateFence");
    VkCommandBufferSubmitInfo cmd_info{VK_STRUCTURE_TYPE_COMMAND_BUFFER_SUBMIT_INFO};
    cmd_info.commandBuffer = cmd;
    VkSubmitInfo2 submit{VK_STRUCTURE_TYPE_SUBMIT_INFO_2};
    submit.commandBufferInfoCount = 1;
    submit.pCommandBufferInfos = &cmd_info;
    PELT_VK_CHECK(vkQueueSubmit2(queue_, 1, &submit, fence.get()));
    PELT_VK_CHECK(vkWaitForFences(device_, 1, fence.address(), VK_TRUE, UINT64_MAX));
}

std::vector<std::string> Context::validation_messages() const {
    std::lock_guard lock(messages_mutex_);
    return messages_;
}

} // namespace pelt::gpu
