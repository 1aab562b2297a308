#pragma once
// SGD with momentum and L2 weight decay, written out (PyTorch's torch.optim.SGD update rule) so
// that its whole state is a name -> tensor map a checkpoint stores and a resume restores
// bit for bit:  d = g + wd * p;  b = d (first step) or mu * b + d;  p -= lr * b.
#include <torch/torch.h>

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace riw::riwnet {

class MomentumSgd {
 public:
  /// Named parameters of a module (those with requires_grad); names key the momentum buffers.
  MomentumSgd(std::vector<std::pair<std::string, torch::Tensor>> parameters, double momentum, double weight_decay);

  /// One update with the gradients now held by the parameters (none -> skipped).
  void step(double lr);
  void zeroGrad();
  /// Scales every gradient so their global L2 norm is at most max_norm (0 = no clipping);
  /// returns the norm before clipping.
  double clipGradNorm(double max_norm);

  const std::map<std::string, torch::Tensor>& momentumBuffers() const { return buffers_; }
  /// Restores buffers saved from momentumBuffers(); names and shapes must match the parameters.
  void setMomentumBuffers(const std::map<std::string, torch::Tensor>& buffers);

 private:
  std::vector<std::pair<std::string, torch::Tensor>> parameters_;
  std::map<std::string, torch::Tensor> buffers_;
  double momentum_, weight_decay_;
};

/// Trainable parameters (requires_grad) of a module by full name.
std::vector<std::pair<std::string, torch::Tensor>> trainableParameters(const torch::nn::Module& model);

}  // namespace riw::riwnet
