#include <riw/riwnet/conv_lstm.hpp>

#include <riw/core/error.hpp>
#include <riw/riwnet/state_dict.hpp>

#include <string>

namespace riw::riwnet {

namespace nn = torch::nn;

ConvLSTMCellImpl::ConvLSTMCellImpl(int64_t input_channels, int64_t hidden_channels, int64_t kernel_size)
    : input_channels_(input_channels), hidden_channels_(hidden_channels), padding_(kernel_size / 2) {
  if (input_channels <= 0 || hidden_channels <= 0)
    throw Error("ConvLSTMCell: channels must be positive, got input " + std::to_string(input_channels) + ", hidden " +
                std::to_string(hidden_channels));
  if (kernel_size <= 0 || kernel_size % 2 == 0)
    throw Error("ConvLSTMCell: kernel_size must be odd (same padding), got " + std::to_string(kernel_size));
  conv = register_module("conv", nn::Conv2d(nn::Conv2dOptions(input_channels + hidden_channels, 4 * hidden_channels,
                                                               kernel_size)
                                                .padding(padding_)
                                                .bias(true)));
}

std::pair<torch::Tensor, torch::Tensor> ConvLSTMCellImpl::forward(const torch::Tensor& x,
                                                                  const std::pair<torch::Tensor, torch::Tensor>& state) {
  const auto& [h, c] = state;
  if (x.dim() != 4 || x.size(1) != input_channels_)
    throw Error("ConvLSTMCell: expected input [B, " + std::to_string(input_channels_) + ", H, W], got " +
                shapeString(x.sizes()));
  if (h.defined() != c.defined()) throw Error("ConvLSTMCell: state needs both h and c, or neither for a zero start");
  const bool zero_start = !h.defined();
  if (!zero_start) {
    const std::vector<int64_t> expected = {x.size(0), hidden_channels_, x.size(2), x.size(3)};
    if (h.sizes() != expected || c.sizes() != expected)
      throw Error("ConvLSTMCell: state must be " + shapeString(expected) + ", got h " + shapeString(h.sizes()) +
                  ", c " + shapeString(c.sizes()));
  }

  // With h = 0 the kernel's h half adds nothing: convolve x with the x half only (no concat, and
  // input/(input+hidden) of the conv work).
  const torch::Tensor gates =
      zero_start ? torch::conv2d(x, conv->weight.narrow(1, 0, input_channels_), conv->bias, 1, padding_)
                 : conv(torch::cat({x, h}, 1));
  const int64_t n = hidden_channels_;
  const torch::Tensor ifo = gates.narrow(1, 0, 3 * n).sigmoid();  // i, f, o in one pass
  const torch::Tensor g = gates.narrow(1, 3 * n, n).tanh();
  const torch::Tensor i = ifo.narrow(1, 0, n), f = ifo.narrow(1, n, n), o = ifo.narrow(1, 2 * n, n);

  torch::Tensor c_next = i * g;
  if (!zero_start) c_next.addcmul_(f, c);  // c' = f * c + i * g (f * 0 skipped at a zero start)
  torch::Tensor h_next = o * torch::tanh(c_next);
  return {std::move(h_next), std::move(c_next)};
}

}  // namespace riw::riwnet
