raslam_add_module(sim
  SOURCES src/world.cpp src/simulator.cpp
  PUBLIC_DEPS raslam::core)
