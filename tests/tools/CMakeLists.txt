raslam_add_gtest(cli_test SOURCES cli_test.cpp simulate_cli_test.cpp LIBRARIES raslam::io raslam::sim raslam::eval)
add_dependencies(cli_test raslam_cli)

# Every published accuracy figure, made again by the bench scripts' commands. The ACES raslam+lc
# run is made once per ctest run (a fixture) and read by the tests that need it: its own figure,
# the map of mode localize.
set(RASLAM_SHARED_RUNS ${PROJECT_BINARY_DIR}/shared-runs)
add_test(NAME shared_run.aces_raslam_lc
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/shared_run.sh $<TARGET_FILE:raslam_cli> ${RASLAM_DEFAULT_DATA_DIR}
          ${RASLAM_SHARED_RUNS}/aces-raslam-lc aces/aces.clf.gz --mode raslam+lc)
# COST: with ctest -j these long runs start first (on a fresh build there are no timings yet), so
# the short tests fill the other slot instead of waiting at the end.
set_tests_properties(shared_run.aces_raslam_lc PROPERTIES
  FIXTURES_SETUP aces_raslam_lc SKIP_RETURN_CODE 77 TIMEOUT 3600 LABELS real_data COST 1000)
raslam_add_gtest(published_figures_test SOURCES published_figures_test.cpp LIBRARIES raslam::io raslam::eval
  PROPERTIES FIXTURES_REQUIRED aces_raslam_lc ENVIRONMENT RASLAM_SHARED_RUNS=${RASLAM_SHARED_RUNS} LABELS real_data
             COST 100)
target_compile_definitions(published_figures_test PRIVATE RASLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(published_figures_test raslam_cli)
if(RASLAM_BUILD_EXAMPLES)
  add_dependencies(published_figures_test raslam_example_05_carmen_to_pcd)
endif()

# One short simulated world per class (issue 15), held to its measured error plus 10 %.
raslam_add_gtest(generalization_test SOURCES generalization_test.cpp LIBRARIES raslam::io raslam::eval
  PROPERTIES COST 50)
add_dependencies(generalization_test raslam_cli)

# docs/options.md is scripts/gen_docs's output for this build's `raslam config --defaults`.
add_test(NAME docs.options_match_the_binary
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/options_doc_test.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:raslam_cli>)
