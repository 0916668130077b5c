# pelt-viewer: the shell renderer in a GLFW window (docs/viewer.md). Debian 12's libglfw3-dev ships a CMake
# package (glfw3Config.cmake, target glfw).
find_package(glfw3 3.3 CONFIG REQUIRED)

# The camera and lighting controls: vector math only, no window, so tests/viewer links it too.
add_library(pelt_viewer_controls STATIC controls.cpp)
target_include_directories(pelt_viewer_controls PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pelt_viewer_controls PUBLIC pelt::engine PRIVATE pelt_warnings)

add_executable(pelt-viewer main.cpp presenter.cpp window.cpp)
# pelt_sample_options: the option parser shared with the other sample programs (samples/common/).
target_link_libraries(pelt-viewer PRIVATE pelt_sample_options pelt_viewer_controls pelt::bake pelt::engine glfw
                                          pelt_warnings)
install(TARGETS pelt-viewer)
