# The committed fuzz corpora replayed as ctests: each harness of fuzz/ (fuzz/harnesses.cmake) built
# with the normal compiler and fuzz/replay_main.cpp in place of libFuzzer as fuzz_replay_<name>,
# and the ctest fuzz_corpus.<name> (label fuzz) giving it every file of fuzz/corpus/<name>/. It
# fails when an input makes the harness throw, abort (a failed check) or crash, and, in the
# RASLAM_SANITIZE build, on a sanitizer report.

add_library(raslam_fuzz_replay OBJECT ${PROJECT_SOURCE_DIR}/fuzz/replay_main.cpp)
target_compile_options(raslam_fuzz_replay PRIVATE -Wall -Wextra)

# raslam_fuzz_harness(<name> <libraries...>)
function(raslam_fuzz_harness name)
  set(target fuzz_replay_${name})
  add_executable(${target} ${PROJECT_SOURCE_DIR}/fuzz/${name}_fuzzer.cpp)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  target_link_libraries(${target} PRIVATE raslam_fuzz_replay ${ARGN})
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  add_test(NAME fuzz_corpus.${name} COMMAND ${target} ${PROJECT_SOURCE_DIR}/fuzz/corpus/${name})
  set_tests_properties(fuzz_corpus.${name} PROPERTIES LABELS fuzz TIMEOUT 600)
endfunction()

include(${PROJECT_SOURCE_DIR}/fuzz/harnesses.cmake)
