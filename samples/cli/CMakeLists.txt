add_executable(pelt main.cpp)
# samples/common/ (argument parsing shared with the other sample programs).
target_include_directories(pelt PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(pelt PRIVATE pelt::bake pelt::engine pelt_warnings)
install(TARGETS pelt)
