#pragma once

// The window side of pelt-viewer (docs/viewer.md): GLFW, a window without a client API (Vulkan draws
// into it through a surface) and the surface. Each owns its handle exactly once.

#include <cstdint>
#include <memory>
#include <vector>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>

#include "pelt/gpu/handle.h"

namespace pelt::viewer {

// glfwInit / glfwTerminate. Throws pelt::Error with GLFW's description when there is no display.
class Glfw {
public:
    Glfw();
    ~Glfw();
    Glfw(const Glfw&) = delete;
    Glfw& operator=(const Glfw&) = delete;

    // The instance extensions a window surface needs (VK_KHR_surface and the platform's); static strings.
    std::vector<const char*> required_instance_extensions() const;
};

// Whether `queue_family` of `device` can present to this platform's windows (no surface needed yet):
// the ContextOptions::queue_family_filter of the viewer.
bool presentation_supported(VkInstance instance, VkPhysicalDevice device, uint32_t queue_family);

// A GLFW window without a client API. Move-only.
class Window {
public:
    Window(uint32_t width, uint32_t height, const char* title);

    GLFWwindow* handle() const { return window_.get(); }
    // The framebuffer size in pixels (0 x 0 while minimised).
    VkExtent2D framebuffer_extent() const;

private:
    struct Destroy {
        void operator()(GLFWwindow* window) const { glfwDestroyWindow(window); }
    };
    std::unique_ptr<GLFWwindow, Destroy> window_;
};

// A VkSurfaceKHR of a window; destroyed before the instance it belongs to (declare it after the context).
class Surface {
public:
    Surface(VkInstance instance, const Window& window);

    VkSurfaceKHR handle() const { return surface_.get(); }

private:
    gpu::Owned<VkSurfaceKHR> surface_;
};

} // namespace pelt::viewer
