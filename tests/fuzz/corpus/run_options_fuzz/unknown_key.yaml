mapper:
  tsdf:
    voxel_sise: 0.1
