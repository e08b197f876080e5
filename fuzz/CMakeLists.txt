# libFuzzer harnesses, one per parser (RASLAM_BUILD_FUZZERS=ON, clang), listed in harnesses.cmake.
# bench/fuzz builds and runs them on copies of corpus/<name>/; tests/fuzz/ replays the corpora.

add_custom_target(fuzzers)

# raslam_fuzz_harness(<name> <libraries...>): executable fuzz_<name> from <name>_fuzzer.cpp.
function(raslam_fuzz_harness name)
  add_executable(fuzz_${name} ${name}_fuzzer.cpp)
  target_compile_options(fuzz_${name} PRIVATE ${RASLAM_WARNING_FLAGS})
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  add_dependencies(fuzzers fuzz_${name})
endfunction()

include(${CMAKE_CURRENT_SOURCE_DIR}/harnesses.cmake)
