# The configuration of the shipped model (segmentation/riwnet/models/default.pt), for
# `riwslam train --config`. The network sections are RiWNetConfig's defaults (half-width
# ResNet-18, RiWFPN with 64 channels, ConvLSTM on P3-P5, light SOLOv2 head, 188x621 input);
# they are written out so the file documents the model. See README "RiWNet: training".
input: {height: 188, width: 621, pad_multiple: 32}
backbone: {depth: 18, width: 0.5}
neck: {type: riwfpn, channels: 64, pti: true, arm: true, bpa: true}
temporal: {enabled: true, levels: [3, 4, 5], kernel: 3}
head: {size: light, num_classes: 1}
train:
  steps: 6000           # about 75 min at 1.35 steps/s on 2 cores (quiet machine); --steps overrides
  batch: 2              # frame pairs per step (the paper's)
  lr: 0.001             # the paper's SGD settings
  momentum: 0.9
  weight_decay: 0.00001
  warmup_steps: 500
  decay_at: [0.75, 0.9166666666666666]
  checkpoint_minutes: 5
  augment: {scale_min: 0.8, scale_max: 1.25, flip_probability: 0.5, brightness: 0.3, contrast: 0.3, saturation: 0.3, hue: 0.03}
