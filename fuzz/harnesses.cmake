# The harnesses of fuzz/, one per parser: raslam_fuzz_harness(<name> <libraries...>) for
# <name>_fuzzer.cpp, whose corpus (seeds and every past finding) is corpus/<name>/.
# fuzz/CMakeLists.txt builds them with libFuzzer (RASLAM_BUILD_FUZZERS) and tests/fuzz/ with the
# replay driver for the corpus ctests (RASLAM_BUILD_TESTS); each defines raslam_fuzz_harness
# before it includes this list.
raslam_fuzz_harness(carmen_reader raslam::io)
raslam_fuzz_harness(relations raslam::io)
raslam_fuzz_harness(tum raslam::io)
raslam_fuzz_harness(g2o raslam::map_io)
raslam_fuzz_harness(victoria_park raslam::io)
raslam_fuzz_harness(config raslam::pipeline)
raslam_fuzz_harness(bt raslam::map_io)
raslam_fuzz_harness(pgm_yaml raslam::map_io)
raslam_fuzz_harness(pcd_scan raslam::io pcl_common)
raslam_fuzz_harness(pcd_directory raslam::io pcl_common)
raslam_fuzz_harness(landmarks raslam::map_io)
