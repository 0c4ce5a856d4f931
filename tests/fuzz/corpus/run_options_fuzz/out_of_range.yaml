mapper:
  tsdf:
    truncation: 1000
  stereo:
    sgbm:
      num_disparities: 100000
  max_memory_mb: nan
