# Fuzzing (docs/reliability.md "Fuzzing"): one libFuzzer target per loader, fuzz_<name>.cpp defining
# LLVMFuzzerTestOneInput, and pelt_fuzz_seeds, which writes their seed corpora. With PELT_FUZZ (the fuzz
# preset: clang, every library built with ASan, UBSan and coverage) each becomes fuzz_<name>, linked with
# libFuzzer, which scripts/fuzz.sh runs. With the test suite (any compiler) each becomes
# pelt_fuzz_replay_<name> (replay_main.cpp), which ctest runs over the seeds and regressions/<name>/.
set(PELT_FUZZ_TARGETS config bake_file density_volume env_map gltf)

find_package(draco CONFIG REQUIRED)
find_package(meshoptimizer CONFIG REQUIRED)
add_executable(pelt_fuzz_seeds make_seeds.cpp)
target_link_libraries(pelt_fuzz_seeds PRIVATE pelt::bake pelt::engine pelt_warnings PkgConfig::OpenImageIO
  draco::draco meshoptimizer::meshoptimizer)
target_include_directories(pelt_fuzz_seeds PRIVATE ${PROJECT_SOURCE_DIR}/tests)

set(seeds ${CMAKE_CURRENT_BINARY_DIR}/seeds)
if(PELT_BUILD_TESTS)
  add_test(NAME FuzzReplay.Seeds COMMAND pelt_fuzz_seeds ${seeds})
  set_tests_properties(FuzzReplay.Seeds PROPERTIES LABELS "unit;fuzz-replay" FIXTURES_SETUP pelt_fuzz_seeds)
endif()

foreach(name IN LISTS PELT_FUZZ_TARGETS)
  if(PELT_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_libraries(fuzz_${name} PRIVATE pelt::bake pelt::engine pelt_warnings)
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  endif()
  if(PELT_BUILD_TESTS)
    add_executable(pelt_fuzz_replay_${name} fuzz_${name}.cpp replay_main.cpp)
    target_link_libraries(pelt_fuzz_replay_${name} PRIVATE pelt::bake pelt::engine pelt_warnings)
    add_test(NAME FuzzReplay.${name}
      COMMAND pelt_fuzz_replay_${name} ${seeds}/${name} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    set_tests_properties(FuzzReplay.${name} PROPERTIES LABELS "unit;fuzz-replay" FIXTURES_REQUIRED pelt_fuzz_seeds)
  endif()
endforeach()
