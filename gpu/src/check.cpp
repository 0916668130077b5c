#include "pelt/gpu/check.h"

#include <string>

namespace pelt::gpu {

const char* result_name(VkResult result) {
    switch (result) {
#define PELT_RESULT_CASE(name)                                                                               \
    case name:                                                                                               \
        return #name;
        PELT_RESULT_CASE(VK_SUCCESS)
        PELT_RESULT_CASE(VK_NOT_READY)
        PELT_RESULT_CASE(VK_TIMEOUT)
        PELT_RESULT_CASE(VK_EVENT_SET)
        PELT_RESULT_CASE(VK_EVENT_RESET)
        PELT_RESULT_CASE(VK_INCOMPLETE)
        PELT_RESULT_CASE(VK_ERROR_OUT_OF_HOST_MEMORY)
        PELT_RESULT_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
        PELT_RESULT_CASE(VK_ERROR_INITIALIZATION_FAILED)
        PELT_RESULT_CASE(VK_ERROR_DEVICE_LOST)
        PELT_RESULT_CASE(VK_ERROR_MEMORY_MAP_FAILED)
        PELT_RESULT_CASE(VK_ERROR_LAYER_NOT_PRESENT)
        PELT_RESULT_CASE(VK_ERROR_EXTENSION_NOT_PRESENT)
        PELT_RESULT_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
        PELT_RESULT_CASE(VK_ERROR_INCOMPATIBLE_DRIVER)
        PELT_RESULT_CASE(VK_ERROR_TOO_MANY_OBJECTS)
        PELT_RESULT_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED)
        PELT_RESULT_CASE(VK_ERROR_FRAGMENTED_POOL)
        PELT_RESULT_CASE(VK_ERROR_UNKNOWN)
        PELT_RESULT_CASE(VK_ERROR_OUT_OF_POOL_MEMORY)
        PELT_RESULT_CASE(VK_ERROR_INVALID_EXTERNAL_HANDLE)
        PELT_RESULT_CASE(VK_ERROR_FRAGMENTATION)
        PELT_RESULT_CASE(VK_ERROR_INVALID_OPAQUE_CAPTURE_ADDRESS)
        PELT_RESULT_CASE(VK_PIPELINE_COMPILE_REQUIRED)
        PELT_RESULT_CASE(VK_ERROR_SURFACE_LOST_KHR)
        PELT_RESULT_CASE(VK_ERROR_NATIVE_WINDOW_IN_USE_KHR)
        PELT_RESULT_CASE(VK_SUBOPTIMAL_KHR)
        PELT_RESULT_CASE(VK_ERROR_OUT_OF_DATE_KHR)
        PELT_RESULT_CASE(VK_ERROR_VALIDATION_FAILED_EXT)
#undef PELT_RESULT_CASE
    default:
        return "VK_RESULT_UNKNOWN";
    }
}

void throw_vulkan_error(VkResult result, const char* call, const char* file, int line) {
    throw Error(std::string("vulkan: ") + call + " failed: " + result_name(result) + " (" +
                std::to_string(int(result)) + ") at " + file + ":" + std::to_string(line));
}

} // namespace pelt::gpu
