# pelt::bake: fur description -> density volume -> SH transfer -> ZH lobes, each stage on the GPU
# (shaders/bake/*.comp) and as a multi-threaded CPU twin, plus the config and the bake file.
file(GLOB pelt_bake_sources CONFIGURE_DEPENDS src/*.cpp)
add_library(pelt_bake ${pelt_bake_sources})
add_library(pelt::bake ALIAS pelt_bake)
set_target_properties(pelt_bake PROPERTIES EXPORT_NAME bake OUTPUT_NAME pelt_bake POSITION_INDEPENDENT_CODE ON)
target_include_directories(pelt_bake PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pelt_bake
  PUBLIC pelt_gpu nlohmann_json::nlohmann_json glm::glm
  PRIVATE PkgConfig::OpenImageIO Threads::Threads
          $<BUILD_INTERFACE:pelt_bake_shaders> $<BUILD_INTERFACE:pelt_shader_common>
          $<BUILD_INTERFACE:pelt_warnings>)
install(TARGETS pelt_bake EXPORT peltTargets)
install(DIRECTORY include/pelt DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
