raslam_add_module(core
  SOURCES src/pose2.cpp src/errors.cpp src/frame.cpp src/stage.cpp src/require.cpp
  PUBLIC_DEPS Eigen3::Eigen)
