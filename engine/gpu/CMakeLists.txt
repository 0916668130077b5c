# pelt::gpu: the Vulkan layer shared by the bake and the renderer (context, buffers, pipelines,
# barriers, timestamps). Depends on nothing else of Pelt's.
file(GLOB pelt_gpu_sources CONFIGURE_DEPENDS src/*.cpp)
add_library(pelt_gpu ${pelt_gpu_sources})
add_library(pelt::gpu ALIAS pelt_gpu)
set_target_properties(pelt_gpu PROPERTIES EXPORT_NAME gpu OUTPUT_NAME pelt_gpu POSITION_INDEPENDENT_CODE ON)
target_include_directories(pelt_gpu PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pelt_gpu PUBLIC Vulkan::Vulkan PRIVATE $<BUILD_INTERFACE:pelt_warnings>)
install(TARGETS pelt_gpu EXPORT peltTargets)
install(DIRECTORY include/pelt DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
