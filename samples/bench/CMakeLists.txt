add_executable(pelt-bench main.cpp)
target_link_libraries(pelt-bench PRIVATE pelt::bake pelt_warnings)
install(TARGETS pelt-bench)
