features:
  enabled: false
  extractor: {min_points: 4, max_radius_meters: 0.4}
