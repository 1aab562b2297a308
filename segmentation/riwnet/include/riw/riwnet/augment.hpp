#pragma once
// Training-time augmentation of a frame pair: scale jitter (resize by s relative to the input
// size, then a random crop or zero pad back to it), a horizontal flip and a colour jitter, each
// drawn once per pair so that frame t, frame t+1 and frame t's mask stay consistent.
#include <riw/riwnet/targets.hpp>
#include <riw/riwnet/train_config.hpp>

#include <opencv2/core.hpp>
#include <torch/torch.h>

#include <cstdint>
#include <random>

namespace riw::riwnet {

/// What one draw decided (exposed for tests).
struct AugmentDraw {
  double scale = 1;
  int offset_x = 0, offset_y = 0;  // crop origin (scale > 1) or paste origin (scale < 1)
  bool flip = false;
  double brightness = 1, contrast = 1, saturation = 1, hue = 0;
};

/// A pair ready for the network: RGB [3, H, W] in [0, 1] at the input size, and frame t's
/// instances at the padded input size (one mask per moving id, class 0).
struct TrainingExample {
  torch::Tensor rgb_t, rgb_t1;
  GroundTruth truth;
};

/// Draws the augmentation of one pair for an input of width x height.
AugmentDraw drawAugment(const AugmentConfig& config, int width, int height, std::mt19937_64& rng);

/// Applies a draw: BGR 8-bit images and a CV_16UC1 id mask of equal size -> a TrainingExample of
/// the input size (width x height), masks zero-padded to padded_width x padded_height.
/// Masks are resized with nearest neighbour; ids that vanish are dropped.
TrainingExample applyAugment(const cv::Mat& image_t, const cv::Mat& image_t1, const cv::Mat& mask_t,
                             const AugmentDraw& draw, int width, int height, int padded_width, int padded_height);

/// The colour jitter alone on an RGB float image [3, H, W] in [0, 1] (torchvision's order:
/// brightness, contrast, saturation, hue), clamped to [0, 1].
torch::Tensor colourJitter(const torch::Tensor& rgb, const AugmentDraw& draw);

/// Instance ids -> GroundTruth (masks [N, H, W] uint8, labels 0), ids in ascending order.
GroundTruth truthFromIds(const cv::Mat& ids);

}  // namespace riw::riwnet
