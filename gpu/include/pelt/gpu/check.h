#pragma once

#include <vulkan/vulkan.h>

#include "pelt/core/error.h"

namespace pelt::gpu {

const char* result_name(VkResult result);

// Throws pelt::Error "<call> failed: VK_ERROR_... at file:line".
[[noreturn]] void throw_vulkan_error(VkResult result, const char* call, const char* file, int line);

} // namespace pelt::gpu

// Always on (not an assert): every Vulkan call whose result matters goes through it.
#define PELT_VK_CHECK(call)                                                                                  \
    do {                                                                                                     \
        const VkResult pelt_vk_result_ = (call);                                                             \
        if (pelt_vk_result_ != VK_SUCCESS) {                                                                 \
            ::pelt::gpu::throw_vulkan_error(pelt_vk_result_, #call, __FILE__, __LINE__);                     \
        }                                                                                                    \
    } while (false)
