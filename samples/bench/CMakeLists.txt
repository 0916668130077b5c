add_executable(pelt-bench main.cpp animated_case.cpp bake_tradeoff_case.cpp direct_fit_case.cpp mesh_accuracy_case.cpp reference_case.cpp reference_store.cpp render_case.cpp render_error_case.cpp skip_case.cpp
                          tradeoff.cpp)
# pelt_shader_common: the SH basis (shaders/common/sh.h) for the ZH sweep's error.
# pelt_sample_options: the option parser shared with the other sample programs (samples/common/).
target_link_libraries(pelt-bench PRIVATE pelt_sample_options pelt::bake pelt::engine pelt_shader_common PkgConfig::OpenImageIO
                                         pelt_warnings)
install(TARGETS pelt-bench)
