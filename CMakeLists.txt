cmake_minimum_required(VERSION 3.25)
project(pelt VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PELT_BUILD_TESTS "Build the test suite" ON)
option(PELT_BUILD_SAMPLES "Build the pelt CLI and the benchmark" ON)
option(PELT_WERROR "Treat warnings as errors" OFF)
option(PELT_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; the fuzz preset)" OFF)

include(GNUInstallDirs)
include(cmake/PeltShaders.cmake)
include(cmake/PeltModule.cmake)

find_package(Vulkan 1.3 REQUIRED)
find_package(glm CONFIG REQUIRED)
find_package(nlohmann_json 3.10 CONFIG REQUIRED)
# OpenImageIO through its pkg-config file: Debian 12's CMake package for it names /usr/include/opencv4
# in its interface, which exists only with OpenCV's development files installed.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OpenImageIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(Threads REQUIRED)

# One warning level for all of Pelt's own targets.
add_library(pelt_warnings INTERFACE)
# -Wno-missing-field-initializers: Vulkan structs are initialised as `VkFoo info{VK_STRUCTURE_TYPE_FOO};`,
# which zero-fills the rest by design. -Wno-restrict on GCC 12: its -O3 false positive in std::string
# (GCC bug 105651).
target_compile_options(pelt_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-missing-field-initializers
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict> $<$<BOOL:${PELT_WERROR}>:-Werror>)

# The fuzz build (docs/reliability.md "Fuzzing"): every library instrumented for libFuzzer's coverage and
# checked by AddressSanitizer and UndefinedBehaviorSanitizer, any report fatal; the targets in tests/fuzz
# add libFuzzer's main.
if(PELT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PELT_FUZZ needs clang (cmake --preset fuzz), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# The layers, bottom up, as the data flows (docs/architecture.md): core (generic) -> gpu (Vulkan) ->
# shaders (SPIR-V, embedded) -> bake (fur -> volume, transfer, lobes) -> engine (lobes + mesh -> pixels).
add_subdirectory(core)
add_subdirectory(gpu)
add_subdirectory(shaders)
add_subdirectory(bake)
add_subdirectory(engine)
if(PELT_BUILD_SAMPLES)
  add_subdirectory(samples)
endif()
if(PELT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
elseif(PELT_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Package: find_package(pelt CONFIG) gives pelt::core, pelt::gpu, pelt::bake and pelt::engine.
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/peltConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/peltConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pelt)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/peltConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(EXPORT peltTargets NAMESPACE pelt:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pelt)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/peltConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/peltConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pelt)
