#pragma once
// ConvLSTM cell (Shi et al., NeurIPS 2015, without peepholes; as ndrplz/ConvLSTM_pytorch): one
// conv "conv" (with bias, "same" padding) over cat(x, h) gives 4*hidden channels, split in the
// order i, f, o, g:
//   i, f, o = sigmoid(.), g = tanh(.);  c' = f * c + i * g;  h' = o * tanh(c').
#include <torch/torch.h>

#include <cstdint>
#include <utility>

namespace riw::riwnet {

class ConvLSTMCellImpl : public torch::nn::Module {
 public:
  /// Non-positive channels or an even kernel_size -> riw::Error.
  ConvLSTMCellImpl(int64_t input_channels, int64_t hidden_channels, int64_t kernel_size = 3);

  /// One step. x [B, input, H, W]; state = (h, c), each [B, hidden, H, W], or two undefined
  /// tensors for a zero start (cheaper than explicit zeros: the h half of the conv is skipped).
  /// Returns (h', c'). Mismatched shapes or a half-defined state -> riw::Error.
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x,
                                                  const std::pair<torch::Tensor, torch::Tensor>& state);

  int64_t hiddenChannels() const { return hidden_channels_; }

 private:
  int64_t input_channels_, hidden_channels_, padding_;
  torch::nn::Conv2d conv{nullptr};
};
TORCH_MODULE(ConvLSTMCell);

}  // namespace riw::riwnet
