find_package(GTest REQUIRED)
include(GoogleTest)

# Where tests find ../shared/assets (they skip cleanly when it is absent) and the pelt CLI.
get_filename_component(PELT_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)

# Math and file tests: no Vulkan.
file(GLOB unit_sources CONFIGURE_DEPENDS unit/*.cpp)
add_executable(pelt_unit_tests ${unit_sources})
target_link_libraries(pelt_unit_tests PRIVATE pelt::bake pelt::engine pelt_shader_common pelt_warnings GTest::gtest_main
  PkgConfig::OpenImageIO)
# PELT_SOURCE_DIR: the tree references_test.cpp scans for paths outside it and names of missing files.
target_compile_definitions(pelt_unit_tests PRIVATE PELT_SHARED_DIR="${PELT_SHARED_DIR}"
  PELT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(pelt_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# sampled_reference_test.cpp: pelt-bench's reference store and block sampler.
target_sources(pelt_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/samples/bench/reference_store.cpp)
target_include_directories(pelt_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/samples/bench)
# gltf_accessor_test.cpp: the engine's private glTF accessor reader, and meshopt/draco encoders for its files.
find_package(TinyGLTF CONFIG REQUIRED)
find_package(draco CONFIG REQUIRED)
find_package(meshoptimizer CONFIG REQUIRED)
target_include_directories(pelt_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src ${PROJECT_SOURCE_DIR}/bake/src)
target_link_libraries(pelt_unit_tests PRIVATE TinyGLTF::TinyGLTF draco::draco meshoptimizer::meshoptimizer)
gtest_discover_tests(pelt_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# GPU-vs-CPU tests on a Vulkan device with the validation layer (and synchronization validation).
file(GLOB gpu_sources CONFIGURE_DEPENDS gpu/*.cpp)
add_executable(pelt_gpu_tests ${gpu_sources})
target_link_libraries(pelt_gpu_tests PRIVATE pelt::bake pelt::engine pelt_shader_common pelt_warnings GTest::gtest_main
  PkgConfig::OpenImageIO)
target_compile_definitions(pelt_gpu_tests PRIVATE PELT_SHARED_DIR="${PELT_SHARED_DIR}")
target_include_directories(pelt_gpu_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
gtest_discover_tests(pelt_gpu_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS gpu)

# The command line, end to end.
file(GLOB cli_sources CONFIGURE_DEPENDS cli/*.cpp)
add_executable(pelt_cli_tests ${cli_sources})
target_link_libraries(pelt_cli_tests PRIVATE pelt::bake pelt_warnings GTest::gtest_main PkgConfig::OpenImageIO)
target_compile_definitions(pelt_cli_tests PRIVATE PELT_CLI="$<TARGET_FILE:pelt>"
  PELT_BENCH="$<TARGET_FILE:pelt-bench>"
  PELT_SHARED_DIR="${PELT_SHARED_DIR}" PELT_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
target_include_directories(pelt_cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(pelt_cli_tests pelt pelt-bench)
gtest_discover_tests(pelt_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cli)

# find_package(pelt CONFIG) from a separate project against an installed tree.
add_test(NAME consumer_find_package
  COMMAND ${CMAKE_COMMAND}
    -DPELT_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
set_tests_properties(consumer_find_package PROPERTIES LABELS consumer)

# pelt-viewer end to end under xvfb-run (a virtual X server), and its camera controls. The windowed tests
# share one X display number pool, so they take turns.
if(TARGET pelt-viewer)
  file(GLOB viewer_sources CONFIGURE_DEPENDS viewer/*.cpp)
  add_executable(pelt_viewer_tests ${viewer_sources})
  target_link_libraries(pelt_viewer_tests PRIVATE pelt::bake pelt::engine pelt_viewer_controls pelt_warnings
    GTest::gtest_main PkgConfig::OpenImageIO)
  target_compile_definitions(pelt_viewer_tests PRIVATE PELT_VIEWER="$<TARGET_FILE:pelt-viewer>")
  target_include_directories(pelt_viewer_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(pelt_viewer_tests pelt-viewer)
  gtest_discover_tests(pelt_viewer_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS viewer RESOURCE_LOCK xvfb)
  # scripts/soak.sh, short (docs/reliability.md "Soak"): 600 viewer frames with 19 re-bakes, with and
  # without validation, and 300 frames of pelt render; no validation message, RSS within the bounds (a
  # leak of more than 0.42 MiB per re-bake fails it).
  add_test(NAME Soak.Short
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/soak.sh --build ${PROJECT_BINARY_DIR}
      --out ${CMAKE_CURRENT_BINARY_DIR}/soak-short --viewer-frames 600 --rebake-every 30 --render-frames 300
      --interval 0.25)
  set_tests_properties(Soak.Short PROPERTIES LABELS "viewer;soak" RESOURCE_LOCK xvfb TIMEOUT 600)
endif()

# The tests' animated character as a file, for scripts/soak.sh (tests/tools/write_character.cpp).
add_executable(pelt_write_character tools/write_character.cpp)
target_link_libraries(pelt_write_character PRIVATE glm::glm nlohmann_json::nlohmann_json PkgConfig::OpenImageIO
  pelt_warnings)
target_include_directories(pelt_write_character PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# AddressSanitizer builds (the asan preset): the dlclose that keeps the Vulkan driver and layers mapped
# until LeakSanitizer's report, preloaded by the asan test preset (docs/reliability.md "Sanitizers").
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*address")
  add_library(pelt_keep_loaded SHARED sanitizers/keep_loaded.cpp)
  target_compile_options(pelt_keep_loaded PRIVATE -fno-sanitize=all)
  target_link_options(pelt_keep_loaded PRIVATE -fno-sanitize=all)
endif()

# Numerical stress: extreme inputs through every stage on both backends (docs/accuracy.md).
file(GLOB stress_sources CONFIGURE_DEPENDS stress/*.cpp)
add_executable(pelt_stress_tests ${stress_sources})
target_link_libraries(pelt_stress_tests PRIVATE pelt::bake pelt::engine pelt_shader_common pelt_warnings GTest::gtest_main
  PkgConfig::OpenImageIO)
target_include_directories(pelt_stress_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
gtest_discover_tests(pelt_stress_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS stress)

# The layering and the function-size rule of docs/architecture.md over the source tree.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME Architecture.LayersAndFunctionSizes
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_architecture.py ${PROJECT_SOURCE_DIR})
set_tests_properties(Architecture.LayersAndFunctionSizes PROPERTIES LABELS unit)

# The fuzz targets replayed over their seeds and regression inputs (tests/fuzz/CMakeLists.txt).
add_subdirectory(fuzz)
