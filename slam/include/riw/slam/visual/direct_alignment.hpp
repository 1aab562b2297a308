#pragma once
// Direct (photometric) alignment of the current image to one or more sets of keyframe points:
// minimises sum_i sum_k rho(r_ik) over the pose and per-keyframe affine brightness (a, b)
// (DSO, Engel et al. TPAMI 2018, Eq. 4; residual defined in photometric_residual.hpp) with
// Levenberg-Marquardt on the SE(3) tangent (left perturbation, T <- exp(xi) T), coarse to fine
// over the image pyramid, robust weights by IRLS.
//
// Why our own Gauss-Newton rather than Ceres: with the fixed pattern offsets the 8 residuals of
// a point share one 2x6 projection Jacobian, so the normal equations are accumulated as
// Jp^T (sum_k w_k g_k g_k^T) Jp per point (a 2x2 sum per residual). That makes one iteration
// over ~2,000 points x 8 residuals a fraction of a millisecond, far below what building and
// solving a Ceres problem per level costs; the tests check this solver against a Ceres
// autodiff solve of the same cost (photometric_cost_ceres.hpp).
#include <riw/core/config.hpp>
#include <riw/core/se3.hpp>
#include <riw/slam/visual/image_pyramid.hpp>
#include <riw/slam/visual/keyframe_points.hpp>
#include <riw/slam/visual/photometric_residual.hpp>

#include <Eigen/Core>
#include <vector>

namespace riw::visual {

/// I_cur ~ exp(a) * I_kf + b.
struct AffineBrightness {
  double a = 0, b = 0;
};

struct DirectAlignmentConfig {
  RobustLoss loss = RobustLoss::kHuber;
  double huber_threshold = 9.0;       // intensity units (DSO's default Huber threshold)
  double t_dof = 5.0;                 // nu of the t-distribution (Kerl et al. 2013 use 5)
  double outlier_threshold = 30.0;    // |r| beyond: outlier (no weight, constant energy) ...
  int max_threshold_doublings = 3;    // ... doubled at a level's start while > half are outliers
  std::vector<int> max_iterations{10, 10, 10};  // per level, index 0 = finest; last repeats
  int coarsest_level = -1;            // -1: the pyramid's coarsest
  int finest_level = 0;               // > 0 stops early (faster, less accurate)
  double convergence_eps = 1e-3;      // stop level l when |delta xi| (m, rad) < eps * 2^l
  int max_point_stride = 8;           // level l uses every min(2^l, this)-th point (1 = all):
                                      //   coarse levels need few points to find the basin
  double lm_lambda = 1e-2;            // initial Levenberg-Marquardt damping (H_ii *= 1 + lambda)
  bool estimate_affine = true;        // optimise (a, b) per reference
  double affine_prior_a = 1e4;        // energy 1/2 lambda_a a^2 keeps (a, b) near the keyframe's
  double affine_prior_b = 1.0;        //   brightness when the points do not constrain them
  double min_depth = 0.1;             // m: points closer in the current frame are not visible
  int min_pattern_inliers = 6;        // a point is an inlier with this many of 8 residuals inside
  int min_inlier_points = 30;         // fewer inliers at the finest level: alignment failed

  void read(ConfigReader& section);
};

/// A set of keyframe points and the fixed transform from its frame into the frame whose pose
/// is optimised ("anchor"): identity for frame-to-keyframe tracking, T_world_kf for the
/// sliding window, where the optimised pose is T_cur_world.
struct AlignmentReference {
  const KeyframePoints* points = nullptr;
  SE3 T_anchor_ref;
  AffineBrightness affine;  // initial value
};

struct AlignmentStats {
  size_t points = 0;          // points with a valid pattern at the level
  size_t visible = 0;         // ... whose pattern projects into the current image
  size_t inliers = 0;         // ... with at least min_pattern_inliers residuals under the cutoff
  size_t residuals = 0;       // residuals under the cutoff
  double visible_ratio = 0;   // visible / points
  double rms_residual = 0;    // over the residuals under the cutoff
  double mean_abs_residual = 0;
  double energy = 0;          // robust energy (incl. outliers' constant and the affine prior)
};

struct AlignmentResult {
  SE3 T_cur_anchor;
  std::vector<AffineBrightness> affine;        // per reference
  AlignmentStats stats;                        // all references, at the finest level
  std::vector<AlignmentStats> per_reference;   // at the finest level
  int iterations = 0;                          // accepted + rejected steps, all levels
  double outlier_threshold = 0;                // the cutoff in use at the finest level
  bool ok = false;                             // finite, enough inliers
};

AlignmentResult alignDirect(const ImagePyramid& current, const PinholeCamera& camera,
                            const std::vector<AlignmentReference>& references, const SE3& T_cur_anchor_guess,
                            const DirectAlignmentConfig& config);

/// Fraction of the points (valid at level 0) that project into the current image (whole
/// pattern inside) at pose T_cur_ref: the keyframe-selection criterion.
double visibleRatio(const KeyframePoints& points, const PinholeCamera& camera, const SE3& T_cur_ref,
                    double min_depth = 0.1);

// ----- building blocks (exposed for tests and for callers that assemble their own problems)

/// How residuals are weighted at one linearisation.
struct ResidualWeighting {
  RobustLoss loss = RobustLoss::kHuber;
  double huber_threshold = 9.0;
  double t_sigma = 10.0, t_dof = 5.0;
  double cutoff = 1e30;
};
/// Robust weight and energy of one residual (|r| <= cutoff assumed).
double residualWeight(const ResidualWeighting& w, double r);
double residualEnergy(const ResidualWeighting& w, double r);

/// Normal equations of one reference at one level, parameters [xi (6); a; b]: H = sum w J^T J,
/// g = sum w J^T r (so the Gauss-Newton step solves H delta = -g), energy = sum rho(r).
struct NormalEquations {
  Eigen::Matrix<double, 8, 8> H = Eigen::Matrix<double, 8, 8>::Zero();
  Eigen::Matrix<double, 8, 1> g = Eigen::Matrix<double, 8, 1>::Zero();
  AlignmentStats stats;
  size_t outlier_residuals = 0;
};
/// When `residuals_out` is given, the residuals under the cutoff are appended to it; only
/// every `point_stride`-th point is used.
NormalEquations accumulateNormalEquations(const ImagePyramid& current, const PinholeCamera& level_camera, int level,
                                          const KeyframePoints& points, const SE3& T_cur_ref,
                                          const AffineBrightness& affine, const ResidualWeighting& weighting,
                                          double min_depth, int min_pattern_inliers,
                                          std::vector<float>* residuals_out = nullptr, int point_stride = 1);

/// One residual with its analytic Jacobian row d r / d [xi; a; b] (unweighted, no cutoff);
/// only points whose whole pattern projects inside the level are returned.
struct PhotometricRow {
  size_t point = 0;
  int k = 0;
  double residual = 0;
  Eigen::Matrix<double, 1, 8> jacobian;
};
std::vector<PhotometricRow> evaluatePhotometric(const ImagePyramid& current, const PinholeCamera& level_camera,
                                                int level, const KeyframePoints& points, const SE3& T_cur_ref,
                                                const AffineBrightness& affine, double min_depth = 0.1);

}  // namespace riw::visual
