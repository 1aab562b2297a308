lidar:
  registration:
    loss:
