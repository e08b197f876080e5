raslam_add_module(sim
  SOURCES src/world.cpp src/simulator.cpp src/world_family.cpp
  PUBLIC_DEPS raslam::core)
