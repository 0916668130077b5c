# GLSL compiled at build time and embedded as SPIR-V (cmake/PeltShaders.cmake).
pelt_add_shaders(TARGET pelt_bake_shaders
  SOURCES bake/voxelize.comp bake/transfer_trace.comp bake/transfer_project.comp bake/zh_fit.comp
  INCLUDE_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
pelt_add_shaders(TARGET pelt_render_shaders
  SOURCES render/band_table.comp render/env_project.comp render/shading_probe.comp render/shell.vert render/shell.frag
    render/skin.comp render/fin_select.comp render/fin.vert render/shell_floor.vert render/shell_floor.frag render/reference_light.comp
  INCLUDE_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  # The shells' and fins' fragment shader: shell.frag with the depth test before it (they write no depth).
  VARIANTS "render/shell.frag|shell_blend|SHELL_EARLY_FRAGMENT_TESTS")

# The polyglot headers, for the C++ twins.
add_library(pelt_shader_common INTERFACE)
target_include_directories(pelt_shader_common INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
