#pragma once

// The window side of pelt-viewer (docs/viewer.md): GLFW, a window without a client API (Vulkan draws
// into it through a surface) and the surface. Each owns its handle exactly once.

#include <cstdint>
#include <vector>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>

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

class Window {
public:
    Window(uint32_t width, uint32_t height, const char* title);
    ~Window();
    Window(const Window&) = delete;
    Window& operator=(const Window&) = delete;

    GLFWwindow* handle() const { return window_; }
    // The framebuffer size in pixels (0 x 0 while minimised).
    VkExtent2D framebuffer_extent() const;

private:
    GLFWwindow* window_ = nullptr;
};

// A VkSurfaceKHR of a window; destroyed before the instance it belongs to (declare it after the context).
class Surface {
public:
    Surface(VkInstance instance, const Window& window);
    ~Surface();
    Surface(const Surface&) = delete;
    Surface& operator=(const Surface&) = delete;

    VkSurfaceKHR handle() const { return surface_; }

private:
    VkInstance instance_ = VK_NULL_HANDLE;
    VkSurfaceKHR surface_ = VK_NULL_HANDLE;
};

} // namespace pelt::viewer
