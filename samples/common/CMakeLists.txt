# The option parser of pelt, pelt-viewer and pelt-bench (options.h), on Debian's CLI11 (libcli11-dev, a CMake
# package: CLI11Config.cmake, target CLI11::CLI11).
find_package(CLI11 CONFIG REQUIRED)

add_library(pelt_sample_options STATIC options.cpp)
# Included as "common/options.h".
target_include_directories(pelt_sample_options PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(pelt_sample_options PUBLIC pelt::core PRIVATE CLI11::CLI11 pelt_warnings)
