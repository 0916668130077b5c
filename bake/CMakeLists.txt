# pelt::bake: fur description -> density volume -> SH transfer -> ZH lobes, each stage on the GPU
# (shaders/bake/*.comp) and as a multi-threaded CPU twin, plus the config and the bake file.
pelt_add_module(bake
  PUBLIC pelt_core pelt_gpu nlohmann_json::nlohmann_json glm::glm
  PRIVATE PkgConfig::OpenImageIO Threads::Threads $<BUILD_INTERFACE:pelt_bake_shaders>
          $<BUILD_INTERFACE:pelt_shader_common>)
