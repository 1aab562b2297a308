#include <riw/core/error.hpp>
#include <riw/slam/visual/photometric_residual.hpp>

namespace riw::visual {

RobustLoss parseRobustLoss(const std::string& name) {
  if (name == "none") return RobustLoss::kNone;
  if (name == "huber") return RobustLoss::kHuber;
  if (name == "t" || name == "student-t" || name == "t-distribution") return RobustLoss::kTDistribution;
  throw Error("unknown robust loss '" + name + "' (expected none, huber or t)");
}

std::string robustLossName(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kNone: return "none";
    case RobustLoss::kHuber: return "huber";
    case RobustLoss::kTDistribution: return "t";
  }
  return "none";
}

double estimateTDistributionScale(const float* residuals, size_t n, double nu, double fallback, int iterations) {
  if (n == 0) return fallback;
  double sum_sq = 0;
  for (size_t i = 0; i < n; ++i) sum_sq += static_cast<double>(residuals[i]) * residuals[i];
  double var = sum_sq / static_cast<double>(n);  // the Gaussian estimate starts the iteration
  if (!(var > 1e-12)) return fallback;
  for (int it = 0; it < iterations; ++it) {
    double acc = 0;
    for (size_t i = 0; i < n; ++i) {
      const double r2 = static_cast<double>(residuals[i]) * residuals[i];
      acc += r2 * (nu + 1.0) / (nu + r2 / var);
    }
    const double next = acc / static_cast<double>(n);
    if (!(next > 1e-12)) break;
    const bool converged = std::abs(next - var) < 1e-6 * var;
    var = next;
    if (converged) break;
  }
  return std::sqrt(var);
}

}  // namespace riw::visual
