add_executable(pelt main.cpp)
target_link_libraries(pelt PRIVATE pelt::bake pelt::engine pelt_warnings)
install(TARGETS pelt)
