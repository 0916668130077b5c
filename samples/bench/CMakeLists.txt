add_executable(pelt-bench main.cpp reference_case.cpp render_case.cpp skip_case.cpp)
target_link_libraries(pelt-bench PRIVATE pelt::bake pelt::engine pelt_warnings)
install(TARGETS pelt-bench)
