{mode: lidar, {plane_voxel: 0.5}: 1, deterministic_masks: true}
