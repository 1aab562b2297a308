#pragma once
// Small RiWNet configurations and images for fast tests.
#include <riw/riwnet/config.hpp>

#include <torch/torch.h>

#include <functional>
#include <string>

namespace riw::riwnet::test {

/// Quarter-width ResNet-18, 32-channel RiWFPN, a 64-channel one-conv head, 64x96 input.
inline RiWNetConfig tinyConfig() {
  RiWNetConfig c = RiWNetConfig::fromString(
      "input: {height: 64, width: 96}\n"
      "backbone: {depth: 18, width: 0.25}\n"
      "neck: {type: riwfpn, channels: 32, pti_embed_channels: 8}\n"
      "head: {channels: 64, stacked_convs: 1, kernel_channels: 32, mask_channels: 32, grids: [12, 10, 8, 6, 4]}\n",
      "tiny.yaml");
  return c;
}

/// RGB [1, 3, h, w] in [0, 1] from a seed.
inline torch::Tensor randomImage(int64_t h, int64_t w, uint64_t seed) {
  torch::manual_seed(seed);
  return torch::rand({1, 3, h, w});
}

/// The message of the exception f throws ("" when none).
inline std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace riw::riwnet::test
