# pelt::engine: the renderer (SH lighting, meshes, fur textures, the shell renderer, the CPU reference
# renderer), the top layer: on pelt::bake (it reads bake files), pelt::gpu and pelt::core.
# glTF meshes (src/mesh.cpp) through Debian's shared libtinygltf, which carries its own stb_image.
find_package(TinyGLTF CONFIG REQUIRED)
pelt_add_module(engine
  PUBLIC pelt_core pelt_gpu pelt_bake glm::glm
  PRIVATE PkgConfig::OpenImageIO Threads::Threads TinyGLTF::TinyGLTF $<BUILD_INTERFACE:pelt_render_shaders>
          $<BUILD_INTERFACE:pelt_shader_common>)
