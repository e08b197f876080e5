# Sanitizer and fuzzer instrumentation for the whole build (libraries, tool, tests, examples).
#
# RASLAM_SANITIZE=ON: AddressSanitizer + UndefinedBehaviorSanitizer, UB fatal
#   (-fno-sanitize-recover); use a build type with debug info (RelWithDebInfo). scripts/sanitize
#   builds build-asan this way and runs ctest with the options and suppressions of
#   cmake/sanitizers/.
# RASLAM_BUILD_FUZZERS=ON (clang only): the same sanitizers plus libFuzzer's coverage
#   instrumentation (-fsanitize=fuzzer-no-link) on every target, and the harnesses of fuzz/,
#   linked with -fsanitize=fuzzer.
#
# The link flags are also put on the exported module targets (RASLAM_SANITIZER_LINK_OPTIONS, see
# raslam_add_module), so a project linking an instrumented install gets the runtime it needs.
set(RASLAM_SANITIZER_LINK_OPTIONS "")
if(RASLAM_SANITIZE OR RASLAM_BUILD_FUZZERS)
  if(RASLAM_BUILD_FUZZERS AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RASLAM_BUILD_FUZZERS needs clang (libFuzzer): CC=clang CXX=clang++")
  endif()
  set(raslam_sanitizers -fsanitize=address,undefined)
  add_compile_options(${raslam_sanitizers} -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  if(RASLAM_BUILD_FUZZERS)
    add_compile_options(-fsanitize=fuzzer-no-link)
  endif()
  add_link_options(${raslam_sanitizers})
  set(RASLAM_SANITIZER_LINK_OPTIONS ${raslam_sanitizers})
endif()
