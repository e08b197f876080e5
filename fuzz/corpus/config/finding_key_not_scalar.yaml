submap:
  ? [max_scans, 3]
  : 4
