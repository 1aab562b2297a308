#include <riw/core/error.hpp>
#include <riw/slam/visual/direct_alignment.hpp>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace riw::visual {

void DirectAlignmentConfig::read(ConfigReader& section) {
  std::string loss_name = robustLossName(loss);
  section.getChoice("loss", loss_name, {"none", "huber", "t", "student-t", "t-distribution"});
  loss = parseRobustLoss(loss_name);
  section.get("huber_threshold", huber_threshold, 0.1, 255.0)
      .get("t_dof", t_dof, 0.5, 1000.0)
      .get("outlier_threshold", outlier_threshold, 1.0, 1000.0)
      .get("max_threshold_doublings", max_threshold_doublings, 0, 10)
      .get("max_iterations", max_iterations)
      .get("coarsest_level", coarsest_level, -1, 10)
      .get("finest_level", finest_level, 0, 10)
      .get("convergence_eps", convergence_eps, 0.0, 1.0)
      .get("max_point_stride", max_point_stride, 1, 1024)
      .get("lm_lambda", lm_lambda, 0.0, 1e6)
      .get("estimate_affine", estimate_affine)
      .get("affine_prior_a", affine_prior_a, 0.0, 1e12)
      .get("affine_prior_b", affine_prior_b, 0.0, 1e12)
      .get("min_depth", min_depth, 0.0, 100.0)
      .get("min_pattern_inliers", min_pattern_inliers, 1, kPatternSize)
      .get("min_inlier_points", min_inlier_points, 0, 1000000);
  if (max_iterations.empty()) section.failKey("max_iterations", "must not be empty");
  for (int it : max_iterations)
    if (it < 0 || it > 1000) section.failKey("max_iterations", "entries must lie in [0, 1000]");
}

double residualWeight(const ResidualWeighting& w, double r) {
  switch (w.loss) {
    case RobustLoss::kNone: return 1.0;
    case RobustLoss::kHuber: return huberWeight(r, w.huber_threshold);
    case RobustLoss::kTDistribution: return tDistributionWeight(r, w.t_sigma, w.t_dof);
  }
  return 1.0;
}

double residualEnergy(const ResidualWeighting& w, double r) {
  switch (w.loss) {
    case RobustLoss::kNone: return 0.5 * r * r;
    case RobustLoss::kHuber: return huberEnergy(r, w.huber_threshold);
    case RobustLoss::kTDistribution: return tDistributionEnergy(r, w.t_sigma, w.t_dof);
  }
  return 0.5 * r * r;
}

namespace {

// Pose of the optimised frame as a float rotation + translation for the inner loop.
struct PoseF {
  Eigen::Matrix3f R;
  Eigen::Vector3f t;
  explicit PoseF(const SE3& T) : R(T.rotation().cast<float>()), t(T.translation().cast<float>()) {}
};

}  // namespace

namespace {

// Robust losses for the inner loop: weight and energy of one residual in one call.
struct PlainLoss {
  void operator()(float r, float& w, float& e) const {
    w = 1.0f;
    e = 0.5f * r * r;
  }
};
struct HuberLoss {
  float k;
  void operator()(float r, float& w, float& e) const {
    const float a = std::abs(r);
    if (a <= k) {
      w = 1.0f;
      e = 0.5f * r * r;
    } else {
      w = k / a;
      e = k * (a - 0.5f * k);
    }
  }
};
struct StudentTLoss {
  float inv_nu_sigma2, nu, half_nu1_sigma2;
  StudentTLoss(double sigma, double nu_)
      : inv_nu_sigma2(static_cast<float>(1.0 / (nu_ * sigma * sigma))),
        nu(static_cast<float>(nu_)),
        half_nu1_sigma2(static_cast<float>(0.5 * (nu_ + 1.0) * sigma * sigma)) {}
  void operator()(float r, float& w, float& e) const {
    const float x = r * r * inv_nu_sigma2;  // r^2 / (nu sigma^2)
    w = (nu + 1.0f) / (nu * (1.0f + x));    // = (nu + 1) / (nu + r^2 / sigma^2)
    e = half_nu1_sigma2 * std::log1p(x);
  }
};

template <class Loss>
NormalEquations accumulateWith(const Loss& loss, const ImagePyramid& current, const PinholeCamera& cam, int level,
                               const KeyframePoints& points, const SE3& T_cur_ref, const AffineBrightness& affine,
                               const ResidualWeighting& weighting, double min_depth, int min_pattern_inliers,
                               std::vector<float>* residuals_out, int point_stride) {
  NormalEquations ne;
  const PoseF T(T_cur_ref);
  const float fx = static_cast<float>(cam.fx), fy = static_cast<float>(cam.fy);
  const float cx = static_cast<float>(cam.cx), cy = static_cast<float>(cam.cy);
  const float ea = static_cast<float>(std::exp(affine.a)), b = static_cast<float>(affine.b);
  const float cutoff = static_cast<float>(weighting.cutoff);
  const double outlier_energy = residualEnergy(weighting, weighting.cutoff);
  const float border = kPatternPadding + 1.0f;
  const std::vector<PatternValues>& ref = points.ref[level];
  const std::vector<uint8_t>& valid = points.valid[level];
  const cv::Mat& image = current.level(level);
  const size_t row_step = image.step1();  // floats per row
  double sum_r2 = 0, sum_abs = 0;

  Eigen::Matrix<double, 6, 6> Hpp = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 2> Hpa = Eigen::Matrix<double, 6, 2>::Zero();
  Eigen::Matrix2d Haa = Eigen::Matrix2d::Zero();
  Eigen::Matrix<double, 6, 1> gp = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Vector2d ga = Eigen::Vector2d::Zero();

  const size_t stride = static_cast<size_t>(std::max(1, point_stride));
  for (size_t i = 0; i < points.size(); i += stride) {
    if (!valid[i]) continue;
    ++ne.stats.points;
    const Eigen::Vector3f pc = T.R * points.xyz[i] + T.t;
    if (!(pc.z() > min_depth)) continue;
    const float iz = 1.0f / pc.z();
    const float u = fx * pc.x() * iz + cx, v = fy * pc.y() * iz + cy;
    if (!current.inside(level, u, v, border)) continue;
    ++ne.stats.visible;

    // Sums over the pattern in image-gradient space (2x2, 2, and the affine cross terms).
    float G00 = 0, G01 = 0, G11 = 0, Gr0 = 0, Gr1 = 0;
    float Ga0 = 0, Ga1 = 0, Gb0 = 0, Gb1 = 0, aa = 0, ab = 0, bb = 0, ra = 0, rb = 0;
    int good = 0;
    float point_r2 = 0, point_abs = 0, point_energy = 0;
    // The pattern's offsets are whole pixels: one set of bilinear weights serves all 8.
    const int iu = static_cast<int>(u), iv = static_cast<int>(v);
    const float du = u - static_cast<float>(iu), dv = v - static_cast<float>(iv);
    const float w00 = (1 - du) * (1 - dv), w01 = du * (1 - dv), w10 = (1 - du) * dv, w11 = du * dv;
    for (int k = 0; k < kPatternSize; ++k) {
      const float* p0 = image.ptr<float>(iv + kPattern[k][1]) + 3 * (iu + kPattern[k][0]);
      const float* p1 = p0 + row_step;
      const float s[3] = {w00 * p0[0] + w01 * p0[3] + w10 * p1[0] + w11 * p1[3],
                          w00 * p0[1] + w01 * p0[4] + w10 * p1[1] + w11 * p1[4],
                          w00 * p0[2] + w01 * p0[5] + w10 * p1[2] + w11 * p1[5]};
      const float r = s[0] - (ea * ref[i][k] + b);
      if (!(std::abs(r) <= cutoff)) {
        ++ne.outlier_residuals;
        ne.stats.energy += outlier_energy;
        continue;
      }
      ++good;
      if (residuals_out) residuals_out->push_back(r);
      float w, e;
      loss(r, w, e);
      point_r2 += r * r;
      point_abs += std::abs(r);
      point_energy += e;
      const float gu = s[1], gv = s[2];
      const float ja = -ea * ref[i][k];  // d r / d a; d r / d b = -1
      G00 += w * gu * gu;
      G01 += w * gu * gv;
      G11 += w * gv * gv;
      Gr0 += w * gu * r;
      Gr1 += w * gv * r;
      Ga0 += w * gu * ja;
      Ga1 += w * gv * ja;
      Gb0 -= w * gu;
      Gb1 -= w * gv;
      aa += w * ja * ja;
      ab -= w * ja;
      bb += w;
      ra += w * r * ja;
      rb -= w * r;
    }
    ne.stats.residuals += good;
    sum_r2 += point_r2;
    sum_abs += point_abs;
    ne.stats.energy += point_energy;
    if (good >= min_pattern_inliers) ++ne.stats.inliers;
    if (good == 0) continue;

    const Eigen::Matrix<double, 2, 6> Jp = projectionJacobian(pc.cast<double>(), cam.fx, cam.fy);
    Eigen::Matrix2d G;
    G << G00, G01, G01, G11;
    const Eigen::Matrix<double, 6, 2> JpT_G = Jp.transpose() * G;
    Hpp.noalias() += JpT_G * Jp;
    gp.noalias() += Jp.transpose() * Eigen::Vector2d(Gr0, Gr1);
    Hpa.col(0).noalias() += Jp.transpose() * Eigen::Vector2d(Ga0, Ga1);
    Hpa.col(1).noalias() += Jp.transpose() * Eigen::Vector2d(Gb0, Gb1);
    Haa(0, 0) += aa;
    Haa(0, 1) += ab;
    Haa(1, 1) += bb;
    ga(0) += ra;
    ga(1) += rb;
  }
  Haa(1, 0) = Haa(0, 1);
  ne.H.topLeftCorner<6, 6>() = Hpp;
  ne.H.topRightCorner<6, 2>() = Hpa;
  ne.H.bottomLeftCorner<2, 6>() = Hpa.transpose();
  ne.H.bottomRightCorner<2, 2>() = Haa;
  ne.g.head<6>() = gp;
  ne.g.tail<2>() = ga;
  if (ne.stats.residuals > 0) {
    ne.stats.rms_residual = std::sqrt(sum_r2 / static_cast<double>(ne.stats.residuals));
    ne.stats.mean_abs_residual = sum_abs / static_cast<double>(ne.stats.residuals);
  }
  if (ne.stats.points > 0)
    ne.stats.visible_ratio = static_cast<double>(ne.stats.visible) / static_cast<double>(ne.stats.points);
  return ne;
}

}  // namespace

NormalEquations accumulateNormalEquations(const ImagePyramid& current, const PinholeCamera& cam, int level,
                                          const KeyframePoints& points, const SE3& T_cur_ref,
                                          const AffineBrightness& affine, const ResidualWeighting& weighting,
                                          double min_depth, int min_pattern_inliers, std::vector<float>* residuals_out,
                                          int point_stride) {
  switch (weighting.loss) {
    case RobustLoss::kHuber:
      return accumulateWith(HuberLoss{static_cast<float>(weighting.huber_threshold)}, current, cam, level, points,
                            T_cur_ref, affine, weighting, min_depth, min_pattern_inliers, residuals_out, point_stride);
    case RobustLoss::kTDistribution:
      return accumulateWith(StudentTLoss(weighting.t_sigma, weighting.t_dof), current, cam, level, points, T_cur_ref,
                            affine, weighting, min_depth, min_pattern_inliers, residuals_out, point_stride);
    case RobustLoss::kNone: break;
  }
  return accumulateWith(PlainLoss{}, current, cam, level, points, T_cur_ref, affine, weighting, min_depth,
                        min_pattern_inliers, residuals_out, point_stride);
}

std::vector<PhotometricRow> evaluatePhotometric(const ImagePyramid& current, const PinholeCamera& cam, int level,
                                                const KeyframePoints& points, const SE3& T_cur_ref,
                                                const AffineBrightness& affine, double min_depth) {
  std::vector<PhotometricRow> rows;
  const double ea = std::exp(affine.a);
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points.valid[level][i]) continue;
    const Eigen::Vector3d pc = T_cur_ref * points.xyz[i].cast<double>();
    if (!(pc.z() > min_depth)) continue;
    const double u = cam.fx * pc.x() / pc.z() + cam.cx, v = cam.fy * pc.y() / pc.z() + cam.cy;
    if (!current.inside(level, static_cast<float>(u), static_cast<float>(v), kPatternPadding + 1.0f)) continue;
    const Eigen::Matrix<double, 2, 6> Jp = projectionJacobian(pc, cam.fx, cam.fy);
    for (int k = 0; k < kPatternSize; ++k) {
      const Eigen::Vector3f s = current.sample(level, static_cast<float>(u + kPattern[k][0]),
                                               static_cast<float>(v + kPattern[k][1]));
      PhotometricRow row;
      row.point = i;
      row.k = k;
      const double ref = points.ref[level][i][k];
      row.residual = s[0] - (ea * ref + affine.b);
      row.jacobian.head<6>() = Eigen::Vector2d(s[1], s[2]).transpose() * Jp;
      row.jacobian(6) = -ea * ref;
      row.jacobian(7) = -1.0;
      rows.push_back(row);
    }
  }
  return rows;
}

double visibleRatio(const KeyframePoints& points, const PinholeCamera& camera, const SE3& T_cur_ref, double min_depth) {
  if (points.size() == 0 || points.valid.empty()) return 0.0;
  const PoseF T(T_cur_ref);
  const float border = kPatternPadding + 1.0f;
  size_t n = 0, seen = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points.valid[0][i]) continue;
    ++n;
    const Eigen::Vector3f pc = T.R * points.xyz[i] + T.t;
    if (!(pc.z() > min_depth)) continue;
    const double u = camera.fx * pc.x() / pc.z() + camera.cx, v = camera.fy * pc.y() / pc.z() + camera.cy;
    if (u >= border && v >= border && u <= camera.width - 1 - border && v <= camera.height - 1 - border) ++seen;
  }
  return n ? static_cast<double>(seen) / static_cast<double>(n) : 0.0;
}

namespace {

// All references linearised at one state; parameters [xi (6); a_0, b_0; a_1, b_1; ...] (the
// affine block is absent when affine estimation is off).
struct Linearization {
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  double energy = 0;
  std::vector<AlignmentStats> per_ref;
  AlignmentStats total;
  size_t outliers = 0;
};

struct State {
  SE3 T;
  std::vector<AffineBrightness> affine;
};

class LevelSolver {
 public:
  LevelSolver(const ImagePyramid& cur, const PinholeCamera& camera, const std::vector<AlignmentReference>& refs,
              const DirectAlignmentConfig& config, int level)
      : cur_(cur), cam_(levelCamera(camera, level)), refs_(refs), config_(config), level_(level) {
    dim_ = 6 + (config.estimate_affine ? 2 * static_cast<int>(refs.size()) : 0);
    stride_ = std::min(1 << level, std::max(1, config.max_point_stride));
  }

  Linearization linearize(const State& s, const ResidualWeighting& w, std::vector<float>* residuals = nullptr) const {
    Linearization lin;
    lin.H = Eigen::MatrixXd::Zero(dim_, dim_);
    lin.g = Eigen::VectorXd::Zero(dim_);
    for (size_t r = 0; r < refs_.size(); ++r) {
      const SE3 T_cur_ref = s.T * refs_[r].T_anchor_ref;
      const NormalEquations ne = accumulateNormalEquations(cur_, cam_, level_, *refs_[r].points, T_cur_ref, s.affine[r],
                                                           w, config_.min_depth, config_.min_pattern_inliers, residuals, stride_);
      lin.H.topLeftCorner<6, 6>() += ne.H.topLeftCorner<6, 6>();
      lin.g.head<6>() += ne.g.head<6>();
      double prior = 0;
      if (config_.estimate_affine) {
        const int o = 6 + 2 * static_cast<int>(r);
        lin.H.block<6, 2>(0, o) += ne.H.topRightCorner<6, 2>();
        lin.H.block<2, 6>(o, 0) += ne.H.bottomLeftCorner<2, 6>();
        lin.H.block<2, 2>(o, o) += ne.H.bottomRightCorner<2, 2>();
        lin.g.segment<2>(o) += ne.g.tail<2>();
        // Prior 1/2 (lambda_a a^2 + lambda_b b^2) towards the keyframe's brightness.
        lin.H(o, o) += config_.affine_prior_a;
        lin.H(o + 1, o + 1) += config_.affine_prior_b;
        lin.g(o) += config_.affine_prior_a * s.affine[r].a;
        lin.g(o + 1) += config_.affine_prior_b * s.affine[r].b;
        prior = 0.5 * (config_.affine_prior_a * s.affine[r].a * s.affine[r].a +
                       config_.affine_prior_b * s.affine[r].b * s.affine[r].b);
      }
      AlignmentStats st = ne.stats;
      st.energy += prior;
      lin.energy += st.energy;
      lin.outliers += ne.outlier_residuals;
      lin.per_ref.push_back(st);
    }
    lin.total = combine(lin.per_ref);
    return lin;
  }

  State apply(const State& s, const Eigen::VectorXd& delta) const {
    State n = s;
    n.T = SE3::exp(delta.head<6>()) * s.T;
    if (config_.estimate_affine)
      for (size_t r = 0; r < n.affine.size(); ++r) {
        n.affine[r].a += delta(6 + 2 * r);
        n.affine[r].b += delta(7 + 2 * r);
      }
    return n;
  }

  int dim() const { return dim_; }

  static AlignmentStats combine(const std::vector<AlignmentStats>& parts) {
    AlignmentStats t;
    double r2 = 0, abs_sum = 0;
    for (const AlignmentStats& p : parts) {
      t.points += p.points;
      t.visible += p.visible;
      t.inliers += p.inliers;
      t.residuals += p.residuals;
      t.energy += p.energy;
      r2 += p.rms_residual * p.rms_residual * static_cast<double>(p.residuals);
      abs_sum += p.mean_abs_residual * static_cast<double>(p.residuals);
    }
    if (t.residuals) {
      t.rms_residual = std::sqrt(r2 / static_cast<double>(t.residuals));
      t.mean_abs_residual = abs_sum / static_cast<double>(t.residuals);
    }
    if (t.points) t.visible_ratio = static_cast<double>(t.visible) / static_cast<double>(t.points);
    return t;
  }

 private:
  const ImagePyramid& cur_;
  PinholeCamera cam_;
  const std::vector<AlignmentReference>& refs_;
  const DirectAlignmentConfig& config_;
  int level_;
  int dim_ = 6;
  int stride_ = 1;
};

}  // namespace

AlignmentResult alignDirect(const ImagePyramid& current, const PinholeCamera& camera,
                            const std::vector<AlignmentReference>& references, const SE3& T_cur_anchor_guess,
                            const DirectAlignmentConfig& config) {
  if (current.empty()) throw Error("visual: alignment on an empty image");
  for (const AlignmentReference& r : references)
    if (!r.points || r.points->levels() < current.levels())
      throw Error("visual: keyframe points lack pyramid levels of the current image");
  if (config.max_iterations.empty()) throw Error("visual: alignment.max_iterations must not be empty");

  State state{T_cur_anchor_guess, {}};
  for (const AlignmentReference& r : references) state.affine.push_back(r.affine);
  AlignmentResult result;
  const int coarsest = config.coarsest_level < 0 ? current.levels() - 1 : std::min(config.coarsest_level, current.levels() - 1);
  const int finest = std::min(config.finest_level, coarsest);

  ResidualWeighting weighting;
  weighting.loss = config.loss;
  weighting.huber_threshold = config.huber_threshold;
  weighting.t_dof = config.t_dof;

  Linearization lin;
  for (int level = coarsest; level >= finest; --level) {
    LevelSolver solver(current, camera, references, config, level);
    // Level start: widen the outlier cutoff while most residuals exceed it (as DSO's coarse
    // tracker does), then fix the t-distribution scale for this level.
    weighting.cutoff = config.outlier_threshold;
    std::vector<float> residuals;
    for (int d = 0;; ++d) {
      residuals.clear();
      lin = solver.linearize(state, weighting, &residuals);
      const size_t n = residuals.size() + lin.outliers;
      if (d >= config.max_threshold_doublings || n == 0 || lin.outliers * 2 <= n) break;
      weighting.cutoff *= 2.0;
    }
    if (config.loss == RobustLoss::kTDistribution) {
      weighting.t_sigma = estimateTDistributionScale(residuals.data(), residuals.size(), config.t_dof,
                                                     config.huber_threshold);
      weighting.t_sigma = std::max(weighting.t_sigma, 0.5);
      lin = solver.linearize(state, weighting);
    }

    const int max_it = config.max_iterations[std::min<size_t>(level, config.max_iterations.size() - 1)];
    double lambda = config.lm_lambda;
    // A coarse level only has to land in the finer level's basin: its tolerance grows with it.
    const double eps = config.convergence_eps * static_cast<double>(1 << level);
    for (int it = 0; it < max_it; ++it) {
      if (lin.total.residuals < static_cast<size_t>(solver.dim())) break;
      Eigen::MatrixXd H = lin.H;
      for (int d = 0; d < solver.dim(); ++d) H(d, d) *= 1.0 + lambda;
      const Eigen::VectorXd delta = -H.ldlt().solve(lin.g);
      ++result.iterations;
      if (!delta.allFinite()) break;
      const State trial = solver.apply(state, delta);
      Linearization trial_lin = solver.linearize(trial, weighting);
      if (trial_lin.energy < lin.energy) {
        state = trial;
        lin = std::move(trial_lin);
        lambda = std::max(lambda * 0.5, 1e-8);
      } else {
        lambda *= 4.0;
      }
      if (delta.head<6>().norm() < eps) break;
    }
    result.outlier_threshold = weighting.cutoff;
  }

  result.T_cur_anchor = state.T;
  result.affine = state.affine;
  result.per_reference = lin.per_ref;
  result.stats = lin.total;
  result.ok = state.T.matrix().allFinite() && result.stats.inliers >= static_cast<size_t>(config.min_inlier_points);
  return result;
}

}  // namespace riw::visual
