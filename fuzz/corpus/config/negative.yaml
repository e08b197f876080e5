scan_match:
  icp:
    max_iterations: -3
