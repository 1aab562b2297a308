# BPA ablation of the shipped model: riwnet_default.yaml without RiWFPN's bottom-up path
# augmentation; PTI and ARM kept, same backbone, ConvLSTM, head, schedule and seed.
# `riwslam train --config riwnet_no_bpa.yaml --seed 1`.
input: {height: 188, width: 621, pad_multiple: 32}
backbone: {depth: 18, width: 0.5}
neck: {type: riwfpn, channels: 64, pti: true, arm: true, bpa: false}
temporal: {enabled: true, levels: [3, 4, 5], kernel: 3}
head: {size: light, num_classes: 1}
train:
  steps: 6000           # the shipped model's budget (riwnet_default.yaml); --steps overrides
  batch: 2              # frame pairs per step (the paper's)
  lr: 0.001             # the paper's SGD settings
  momentum: 0.9
  weight_decay: 0.00001
  warmup_steps: 500
  decay_at: [0.75, 0.9166666666666666]
  checkpoint_minutes: 5
  augment: {scale_min: 0.8, scale_max: 1.25, flip_probability: 0.5, brightness: 0.3, contrast: 0.3, saturation: 0.3, hue: 0.03}
