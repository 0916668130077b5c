# pelt::engine: the renderer, on top of pelt::bake (it reads bake files and can bake on demand) and
# pelt::gpu. So far its lighting: directional lights, constant ambient and environment
# maps projected to SH (shaders/render/env_project.comp, with a CPU twin).
# glTF meshes (src/mesh.cpp) through Debian's shared libtinygltf, which carries its own stb_image.
find_package(TinyGLTF CONFIG REQUIRED)
file(GLOB pelt_engine_sources CONFIGURE_DEPENDS src/*.cpp)
add_library(pelt_engine ${pelt_engine_sources})
add_library(pelt::engine ALIAS pelt_engine)
set_target_properties(pelt_engine PROPERTIES EXPORT_NAME engine OUTPUT_NAME pelt_engine POSITION_INDEPENDENT_CODE ON)
target_include_directories(pelt_engine PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pelt_engine
  PUBLIC pelt_bake pelt_gpu glm::glm
  PRIVATE PkgConfig::OpenImageIO Threads::Threads TinyGLTF::TinyGLTF
          $<BUILD_INTERFACE:pelt_render_shaders> $<BUILD_INTERFACE:pelt_shader_common>
          $<BUILD_INTERFACE:pelt_warnings>)
install(TARGETS pelt_engine EXPORT peltTargets)
install(DIRECTORY include/pelt DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
