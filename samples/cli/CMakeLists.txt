# samples/common/: the option parser shared with pelt-viewer and pelt-bench, whose directories come after
# this one.
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../common ${CMAKE_CURRENT_BINARY_DIR}/../common)

# One file per command (commands.h).
add_executable(pelt main.cpp commands.cpp bake_command.cpp info_command.cpp render_command.cpp sh_command.cpp)
target_link_libraries(pelt PRIVATE pelt_sample_options pelt::bake pelt::engine pelt_warnings)
install(TARGETS pelt)
