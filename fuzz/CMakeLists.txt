# libFuzzer harnesses, one per parser (RASLAM_BUILD_FUZZERS=ON, clang). bench/fuzz builds and runs
# them on copies of corpus/<name>/.

# raslam_add_fuzzer(<name> SOURCES <sources...> LIBRARIES <libraries...>): executable fuzz_<name>.
function(raslam_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES" ${ARGN})
  add_executable(fuzz_${name} ${ARG_SOURCES})
  target_compile_options(fuzz_${name} PRIVATE -Wall -Wextra)
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_LIBRARIES})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  add_dependencies(fuzzers fuzz_${name})
endfunction()

add_custom_target(fuzzers)
raslam_add_fuzzer(carmen_reader SOURCES carmen_reader_fuzzer.cpp LIBRARIES raslam::io)
raslam_add_fuzzer(relations SOURCES relations_fuzzer.cpp LIBRARIES raslam::io)
raslam_add_fuzzer(tum SOURCES tum_fuzzer.cpp LIBRARIES raslam::io)
raslam_add_fuzzer(g2o SOURCES g2o_fuzzer.cpp LIBRARIES raslam::loop_closure)
raslam_add_fuzzer(victoria_park SOURCES victoria_park_fuzzer.cpp LIBRARIES raslam::io)
raslam_add_fuzzer(config SOURCES config_fuzzer.cpp LIBRARIES raslam::pipeline)
