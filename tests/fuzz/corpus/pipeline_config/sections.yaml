mode: visual-lidar
fuse_map: true
segmentation_policy: async
max_mask_lag: 5
lidar:
  registration:
    max_iterations: 10
    loss: huber
visual:
  pyramid_levels: 4
keyframes:
  min_visible_ratio: 0.6
dynamic:
  mask_dilation: 3
fusion:
  resolution: 0.2
