preprocess:
  max_range_meters: .inf
  min_range_meters: -.inf
scan_match:
  gap_seconds: .nan
