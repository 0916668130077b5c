#include "window.h"

#include <algorithm>
#include <string>

#include "pelt/core/error.h"
#include "pelt/gpu/check.h"

namespace pelt::viewer {
namespace {

// GLFW reports errors through a callback; the last one goes into the exception that follows it.
std::string last_glfw_error;

void on_glfw_error(int code, const char* description) {
    last_glfw_error = "GLFW error " + std::to_string(code) + ": " + (description ? description : "");
}

std::string glfw_error() {
    return last_glfw_error.empty() ? std::string("no description") : last_glfw_error;
}

} // namespace

Glfw::Glfw() {
    glfwSetErrorCallback(&on_glfw_error);
    if (!glfwInit()) {
        throw Error("cannot open a window (" + glfw_error() +
                    "); is DISPLAY set? (xvfb-run runs it headless)");
    }
    if (!glfwVulkanSupported()) {
        glfwTerminate();
        throw Error("GLFW found no Vulkan loader (" + glfw_error() + ")");
    }
}

Glfw::~Glfw() {
    glfwTerminate();
}

std::vector<const char*> Glfw::required_instance_extensions() const {
    uint32_t count = 0;
    const char** names = glfwGetRequiredInstanceExtensions(&count);
    if (!names) {
        throw Error("GLFW cannot create Vulkan surfaces on this platform (" + glfw_error() + ")");
    }
    return std::vector<const char*>(names, names + count);
}

bool presentation_supported(VkInstance instance, VkPhysicalDevice device, uint32_t queue_family) {
    return glfwGetPhysicalDevicePresentationSupport(instance, device, queue_family) == GLFW_TRUE;
}

Window::Window(uint32_t width, uint32_t height, const char* title) {
    glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
    glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
    window_.reset(glfwCreateWindow(int(width), int(height), title, nullptr, nullptr));
    if (!window_) {
        throw Error("cannot create a " + std::to_string(width) + " x " + std::to_string(height) +
                    " window (" + glfw_error() + ")");
    }
}

VkExtent2D Window::framebuffer_extent() const {
    int width = 0;
    int height = 0;
    glfwGetFramebufferSize(window_.get(), &width, &height);
    return {uint32_t(std::max(width, 0)), uint32_t(std::max(height, 0))};
}

Surface::Surface(VkInstance instance, const Window& window) {
    VkSurfaceKHR surface = VK_NULL_HANDLE;
    PELT_VK_CHECK(glfwCreateWindowSurface(instance, window.handle(), nullptr, &surface));
    surface_ = gpu::Owned<VkSurfaceKHR>(instance, surface);
}

} // namespace pelt::viewer
