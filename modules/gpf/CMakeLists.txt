raslam_add_module(gpf
  SOURCES src/gaussian_particle_filter.cpp src/likelihood_term.cpp src/gaussian_density.cpp
  PUBLIC_DEPS raslam::core)
