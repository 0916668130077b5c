# pelt::engine: the renderer (SH lighting, meshes, fur textures, the shell renderer, the CPU reference
# renderer), the top layer: on pelt::bake (it reads bake files), pelt::gpu and pelt::core.
# glTF meshes (src/mesh.cpp) through Debian's shared libtinygltf, which carries its own stb_image; its
# compressed forms (src/gltf_accessor.cpp) through Debian's libdraco (KHR_draco_mesh_compression) and
# libmeshoptimizer (EXT_meshopt_compression), both shared.
find_package(TinyGLTF CONFIG REQUIRED)
find_package(draco CONFIG REQUIRED)
find_package(meshoptimizer CONFIG REQUIRED)
pelt_add_module(engine
  PUBLIC pelt_core pelt_gpu pelt_bake glm::glm
  PRIVATE PkgConfig::OpenImageIO Threads::Threads TinyGLTF::TinyGLTF draco::draco meshoptimizer::meshoptimizer
          $<BUILD_INTERFACE:pelt_render_shaders> $<BUILD_INTERFACE:pelt_shader_common>)
