{mode: lidar, lidar: {plane_voxel: 0.5}, deterministic_masks: true}
