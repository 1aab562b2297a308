#include <riw/core/error.hpp>
#include <riw/riwnet/sgd.hpp>

#include <cmath>

namespace riw::riwnet {

MomentumSgd::MomentumSgd(std::vector<std::pair<std::string, torch::Tensor>> parameters, double momentum,
                         double weight_decay)
    : parameters_(std::move(parameters)), momentum_(momentum), weight_decay_(weight_decay) {}

void MomentumSgd::step(double lr) {
  torch::NoGradGuard no_grad;
  for (auto& [name, p] : parameters_) {
    const torch::Tensor& g = p.grad();
    if (!g.defined()) continue;
    torch::Tensor d = weight_decay_ != 0 ? g.add(p, weight_decay_) : g.clone();
    auto it = buffers_.find(name);
    if (it == buffers_.end()) {
      it = buffers_.emplace(name, d).first;
    } else {
      it->second.mul_(momentum_).add_(d);
    }
    p.add_(it->second, -lr);
  }
}

void MomentumSgd::zeroGrad() {
  for (auto& [name, p] : parameters_)
    if (p.grad().defined()) p.mutable_grad().zero_();
}

double MomentumSgd::clipGradNorm(double max_norm) {
  torch::NoGradGuard no_grad;
  double sum = 0;
  for (auto& [name, p] : parameters_)
    if (p.grad().defined()) sum += p.grad().pow(2).sum().item<double>();
  const double norm = std::sqrt(sum);
  if (max_norm > 0 && norm > max_norm) {
    const double scale = max_norm / (norm + 1e-6);  // as torch.nn.utils.clip_grad_norm_
    for (auto& [name, p] : parameters_)
      if (p.grad().defined()) p.mutable_grad().mul_(scale);
  }
  return norm;
}

void MomentumSgd::setMomentumBuffers(const std::map<std::string, torch::Tensor>& buffers) {
  std::map<std::string, torch::Tensor> checked;
  for (const auto& [name, b] : buffers) {
    const torch::Tensor* param = nullptr;
    for (const auto& [n, p] : parameters_)
      if (n == name) param = &p;
    if (!param) throw Error("momentum buffer '" + name + "' has no parameter of that name");
    if (b.sizes() != param->sizes()) throw Error("momentum buffer '" + name + "' does not have its parameter's shape");
    checked.emplace(name, b.clone().to(param->dtype()));
  }
  buffers_ = std::move(checked);
}

std::vector<std::pair<std::string, torch::Tensor>> trainableParameters(const torch::nn::Module& model) {
  std::vector<std::pair<std::string, torch::Tensor>> out;
  for (const auto& item : model.named_parameters(true))
    if (item.value().requires_grad()) out.emplace_back(item.key(), item.value());
  return out;
}

}  // namespace riw::riwnet
