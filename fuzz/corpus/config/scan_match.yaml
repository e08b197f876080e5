preprocess:
  min_range_meters: 0.1
  max_range_meters: 40
scan_match:
  fuse_odometry: true
  velocity_window_frames: 5
  icp:
    max_iterations: 30
    max_correspondence_distance_meters: 0.5
loop_closure:
  keyframe_distance_meters: 0.5
  optimizer:
    kernel_width: 1.0
