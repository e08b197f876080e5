raslam_add_module(gpf
  SOURCES src/gaussian_particle_filter.cpp src/likelihood_term.cpp src/gaussian_density.cpp
          src/grid_likelihood_term.cpp src/feature_likelihood_term.cpp src/localizer.cpp
  PUBLIC_DEPS raslam::core raslam::grid raslam::ramf)
