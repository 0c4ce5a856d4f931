max_frames: many
mapper:
  tsdf:
    voxel_size: [1, 2]
