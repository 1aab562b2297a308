// Trajectory metrics against known answers: closed-form constructed trajectories and the real
// KITTI ground truth in ../shared/data/kitti-gt-poses.
#include <riw/core/error.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/slam/trajectory_metrics.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "test_support.hpp"

namespace riw::slam {
namespace {

using test::sharedData;

constexpr double kDeg = M_PI / 180.0;
const std::vector<double> kLengths{100, 200, 300, 400, 500, 600, 700, 800};

Eigen::Matrix3d rotY(double a) { return so3Exp(Eigen::Vector3d(0, a, 0)); }

/// Ground truth driving straight ahead along the camera z axis, `step` metres per frame.
Trajectory straightLine(int frames, double step) {
  Trajectory t;
  for (int i = 0; i < frames; ++i) t.emplace_back(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, i * step));
  return t;
}

/// Same rotations, translations scaled by s about the origin.
Trajectory scaled(const Trajectory& poses, double s) {
  Trajectory out;
  for (const SE3& T : poses) out.emplace_back(T.quaternion(), s * T.translation());
  return out;
}

Trajectory loadGt(const std::string& seq) { return kitti::readPoses(sharedData("kitti-gt-poses/poses/" + seq + ".txt")); }

/// The devkit's segment enumeration written the devkit's way (a linear scan), used as an
/// independent reference for segment counts and for the expected values below.
struct RefSegment {
  int first, last;
  double length;
};
std::vector<RefSegment> referenceSegments(const Trajectory& gt) {
  std::vector<double> dist{0.0};
  for (size_t i = 1; i < gt.size(); ++i) dist.push_back(dist.back() + (gt[i].translation() - gt[i - 1].translation()).norm());
  std::vector<RefSegment> out;
  for (size_t first = 0; first < gt.size(); first += 10)
    for (double len : kLengths)
      for (size_t i = first; i < dist.size(); ++i)
        if (dist[i] > dist[first] + len) {
          out.push_back({static_cast<int>(first), static_cast<int>(i), len});
          break;
        }
  return out;
}

/// Segments of length L on straightLine(frames, step) with step = 1/k m: a segment starting at f
/// ends at f + k L + 1 (the first frame strictly beyond L), so it exists iff f + kL + 1 <= frames-1.
int straightLineSegments(int frames, int frames_per_metre, double length) {
  const int span = static_cast<int>(frames_per_metre * length) + 1;
  const int max_first = frames - 1 - span;
  return max_first < 0 ? 0 : max_first / 10 + 1;
}

// --- path distances and segment ends -----------------------------------------------------------

TEST(TrajectoryDistances, StraightLineAndSegmentEnds) {
  const Trajectory line = straightLine(301, 1.0);
  const std::vector<double> dist = trajectoryDistances(line);
  ASSERT_EQ(dist.size(), 301u);
  EXPECT_DOUBLE_EQ(dist[0], 0.0);
  EXPECT_DOUBLE_EQ(dist[300], 300.0);
  // First frame strictly beyond start + length (devkit: dist[i] > dist[first] + len).
  EXPECT_EQ(lastFrameFromSegmentLength(dist, 0, 100), 101);
  EXPECT_EQ(lastFrameFromSegmentLength(dist, 37, 100), 138);
  EXPECT_EQ(lastFrameFromSegmentLength(dist, 199, 100), 300);
  EXPECT_EQ(lastFrameFromSegmentLength(dist, 200, 100), -1);  // would need frame 301
  EXPECT_EQ(lastFrameFromSegmentLength(dist, 400, 100), -1);
}

TEST(TrajectoryDistances, BinarySearchMatchesDevkitLinearScanOnRealGroundTruth) {
  RIW_REQUIRE_DATA("kitti-gt-poses/poses");
  const Trajectory gt = loadGt("00");
  const std::vector<RefSegment> ref = referenceSegments(gt);
  const KittiMetricResult r = kittiOdometryMetric(gt, gt);
  ASSERT_EQ(r.segments.size(), ref.size());
  for (size_t k = 0; k < ref.size(); ++k) {
    ASSERT_EQ(r.segments[k].first_frame, ref[k].first);
    ASSERT_EQ(r.segments[k].last_frame, ref[k].last);
    ASSERT_EQ(r.segments[k].length_m, ref[k].length);
  }
}

// --- KITTI devkit metric: closed-form constructions --------------------------------------------

// A straight line at 1/64 m per frame (exact in binary, so the path distances are exact), and an
// estimate whose translations are exactly 1% too long. For a segment of nominal length L the
// ground truth moves n = 64 L + 1 frames, i.e. L + 1/64 m; the estimate moves 1.01 times that
// along the same direction with the same (identity) rotations, so
//   E = (inv(P_a) P_b)^-1 (inv(G_a) G_b) = [I, -0.01 (L + 1/64) e_z]
//   t_err = 0.01 (L + 1/64) / L = 1% * (1 + 1/(64 L)),  r_err = 0.
// Averaged over all segments that is 1.0000x %, which the devkit reports as 1.000 %.
TEST(KittiMetric, OnePercentScaleErrorGivesOnePercent) {
  const int k = 64, frames = 900 * k + 1;  // 900 m
  const Trajectory gt = straightLine(frames, 1.0 / k);
  const KittiMetricResult r = kittiOdometryMetric(gt, scaled(gt, 1.01));

  double sum = 0;
  int count = 0;
  for (double L : kLengths) {
    const int c = straightLineSegments(frames, k, L);
    sum += c * 0.01 * (L + 1.0 / k) / L;
    count += c;
  }
  ASSERT_EQ(r.num_segments, count);
  EXPECT_NEAR(r.t_err_percent, 100.0 * sum / count, 1e-10);
  EXPECT_LT(r.r_err_deg_per_100m, 1e-9);
  char printed[32];
  std::snprintf(printed, sizeof(printed), "%.3f", r.t_err_percent);
  EXPECT_STREQ(printed, "1.000");

  // Per-length averages (the devkit's *_tl plot data) and the devkit's speed.
  ASSERT_EQ(r.per_length.size(), kLengths.size());
  for (size_t i = 0; i < kLengths.size(); ++i) {
    const double L = kLengths[i];
    EXPECT_EQ(r.per_length[i].length_m, L);
    EXPECT_EQ(r.per_length[i].num_segments, straightLineSegments(frames, k, L));
    EXPECT_NEAR(r.per_length[i].t_err_percent, 1.0 * (L + 1.0 / k) / L, 1e-10);
  }
  const KittiSegmentError& s = r.segments.front();  // first frame 0, length 100
  EXPECT_EQ(s.last_frame, 100 * k + 1);
  EXPECT_NEAR(s.speed_mps, 100.0 / (0.1 * (100 * k + 2)), 1e-12);
}

// Ground truth: straight ahead, d = 1 m per frame. Estimate: the same 1 m forward step per frame
// but a constant yaw-rate bias of w per frame, integrated: P_{k+1} = P_k M, M = [R_y(w), d e_z].
// Over a segment of n frames the estimate's relative motion is M^n = [R_y(n w), t_p] with
//   t_p = d sum_{j<n} R_y(j w) e_z = d (S_s, 0, S_c),
//   S_s = sin((n-1)w/2) sin(n w/2) / sin(w/2),  S_c = cos((n-1)w/2) sin(n w/2) / sin(w/2),
// and the ground truth's is [I, n d e_z]. So E = (M^n)^-1 [I, n d e_z] = [R_y(-n w), ...]:
//   r_err = n w / L                                    (angle of R_y(-n w), n w < pi)
//   t_err = |n d e_z - t_p| / L = d sqrt(S_s^2 + (n - S_c)^2) / L
// with n = L/d + 1 (first frame strictly beyond L). The metric is the mean over segments, i.e.
// the count-weighted mean over lengths with c_L segments of length L.
TEST(KittiMetric, ConstantYawRateBiasGivesClosedFormRotationError) {
  const int frames = 1001;
  const double d = 1.0, w = 0.05 * kDeg;  // 0.5 deg/s yaw-rate bias at 10 Hz
  const Trajectory gt = straightLine(frames, d);
  Trajectory est{SE3()};
  const SE3 M(rotY(w), Eigen::Vector3d(0, 0, d));
  for (int i = 1; i < frames; ++i) est.push_back(est.back() * M);

  double r_sum = 0, t_sum = 0;
  int count = 0;
  for (double L : kLengths) {
    const int c = straightLineSegments(frames, 1, L);
    const double n = L / d + 1;
    const double ss = std::sin((n - 1) * w / 2) * std::sin(n * w / 2) / std::sin(w / 2);
    const double sc = std::cos((n - 1) * w / 2) * std::sin(n * w / 2) / std::sin(w / 2);
    r_sum += c * n * w / L;
    t_sum += c * d * std::sqrt(ss * ss + (n - sc) * (n - sc)) / L;
    count += c;
  }
  const KittiMetricResult r = kittiOdometryMetric(gt, est);
  ASSERT_EQ(r.num_segments, count);
  const double expected_r = r_sum / count / kDeg * 100.0;  // deg / 100 m
  EXPECT_NEAR(r.r_err_deg_per_100m, expected_r, 1e-9 * expected_r);
  EXPECT_NEAR(r.t_err_percent, 100.0 * t_sum / count, 1e-9);
  // Sanity of the closed form itself: about w (L+1)/L per metre, i.e. ~5 deg/100 m.
  EXPECT_GT(expected_r, 5.0);
  EXPECT_LT(expected_r, 5.06);
}

TEST(KittiMetric, ShorterThanTheShortestSegmentHasNoSegments) {
  const Trajectory gt = straightLine(60, 1.0);  // 59 m
  const KittiMetricResult r = kittiOdometryMetric(gt, scaled(gt, 1.2));
  EXPECT_EQ(r.num_segments, 0);
  EXPECT_TRUE(std::isnan(r.t_err_percent));
  EXPECT_TRUE(std::isnan(r.r_err_deg_per_100m));
  for (const auto& a : r.per_length) EXPECT_EQ(a.num_segments, 0);
}

TEST(KittiMetric, RejectsMismatchedOrNonFiniteInput) {
  const Trajectory gt = straightLine(10, 1.0);
  EXPECT_THROW(kittiOdometryMetric(gt, straightLine(9, 1.0)), Error);
  EXPECT_THROW(kittiOdometryMetric(Trajectory{}, Trajectory{}), Error);
  Trajectory bad = gt;
  bad[4].translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(kittiOdometryMetric(gt, bad), Error);
  EXPECT_THROW(relativePoseErrorFrames(gt, straightLine(9, 1.0)), Error);
  EXPECT_THROW(absoluteTrajectoryError(gt, straightLine(11, 1.0)), Error);
}

// --- KITTI devkit metric on the real ground truth ----------------------------------------------

TEST(KittiMetricRealGt, GroundTruthAgainstItselfIsZeroOnAllSequences) {
  RIW_REQUIRE_DATA("kitti-gt-poses/poses");
  const int expected_frames[] = {4541, 1101, 4661, 801, 271, 2761, 1101, 1101, 4071, 1591, 1201};
  for (int seq = 0; seq <= 10; ++seq) {
    char name[8];
    std::snprintf(name, sizeof(name), "%02d", seq);
    const Trajectory gt = loadGt(name);
    ASSERT_EQ(static_cast<int>(gt.size()), expected_frames[seq]) << name;
    const TrajectoryEvaluation e = evaluateTrajectory(gt, gt);
    EXPECT_EQ(e.kitti.num_segments, static_cast<int>(referenceSegments(gt).size())) << name;
    EXPECT_GT(e.kitti.num_segments, 0) << name;
    EXPECT_LT(e.kitti.t_err_percent, 1e-9) << name;
    // acos of a trace that rounds to 1 - 1e-16 is ~1e-8 rad: the devkit's own noise floor.
    EXPECT_LT(e.kitti.r_err_deg_per_100m, 1e-5) << name;
    EXPECT_LT(e.rpe_frame.trans_rmse_m, 1e-9) << name;
    EXPECT_LT(e.rpe_delta.trans_rmse_m, 1e-9) << name;
    EXPECT_LT(e.rpe_delta.rot_rmse_deg, 1e-6) << name;
    EXPECT_LT(e.ate_se3.rmse_m, 1e-9) << name;
  }
}

// Translations scaled by 1.01 about the origin, rotations untouched: for any segment
// inv(P_a) P_b = [R_ab, 1.01 t_ab] with (R_ab, t_ab) = inv(G_a) G_b, hence
//   E = [R_ab^T R_ab, R_ab^T (t_ab - 1.01 t_ab)],  |t(E)| = 0.01 |t_b - t_a|,  angle(E) = 0.
// So t_err = 1% * mean(|t_b - t_a| / L): the chord over the nominal length, computed here from
// the positions alone. The chord is at most the segment's path, which exceeds L by less than
// one frame step; on the urban loops of 00 and 07, which bring long segments nearly back to
// their start, it is far shorter: about 0.62% instead of 1%.
TEST(KittiMetricRealGt, ScaledTranslationsGiveOnePercentOfTheChordOverLength) {
  RIW_REQUIRE_DATA("kitti-gt-poses/poses");
  for (const char* seq : {"07", "00"}) {
    const Trajectory gt = loadGt(seq);
    const std::vector<RefSegment> segs = referenceSegments(gt);
    double expected = 0;
    for (const auto& s : segs) expected += 0.01 * (gt[s.last].translation() - gt[s.first].translation()).norm() / s.length;
    expected = 100.0 * expected / segs.size();
    const KittiMetricResult r = kittiOdometryMetric(gt, scaled(gt, 1.01));
    EXPECT_NEAR(r.t_err_percent, expected, 1e-9) << seq;
    EXPECT_LT(r.r_err_deg_per_100m, 1e-5) << seq;
    EXPECT_LT(r.t_err_percent, 1.0) << seq;
    EXPECT_GT(r.t_err_percent, 0.5) << seq;
  }
}

// A different world frame, est_i = T G_i: inv(T G_a) T G_b = inv(G_a) G_b, so the metric is 0.
TEST(KittiMetricRealGt, ChangeOfWorldFrameIsInvisible) {
  RIW_REQUIRE_DATA("kitti-gt-poses/poses");
  const Trajectory gt = loadGt("07");
  const SE3 T = SE3::exp((Vector6d() << 120.0, -4.0, 33.0, 0.2, -1.1, 0.4).finished());
  Trajectory est;
  for (const SE3& G : gt) est.push_back(T * G);
  const KittiMetricResult r = kittiOdometryMetric(gt, est);
  EXPECT_LT(r.t_err_percent, 1e-9);
  EXPECT_LT(r.r_err_deg_per_100m, 1e-5);
}

/// The raw 3x4 rows of a KITTI pose file, as the devkit reads them (no re-orthonormalisation).
PoseMatrices readRawMatrices(const std::string& path) {
  PoseMatrices out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    Eigen::Matrix4d P = Eigen::Matrix4d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) ss >> P(r, c);
    if (ss) out.push_back(P);
  }
  return out;
}

// The SE3 path re-orthonormalises the %e-rounded rotations; the raw-matrix path does what the
// devkit does. On a perturbed real trajectory both agree far below the printed precision.
TEST(KittiMetricRealGt, RawMatrixPathAgreesWithSE3Path) {
  RIW_REQUIRE_DATA("kitti-gt-poses/poses");
  const std::string path = sharedData("kitti-gt-poses/poses/07.txt");
  const PoseMatrices raw = readRawMatrices(path);
  const Trajectory gt = kitti::readPoses(path);
  ASSERT_EQ(raw.size(), gt.size());
  // Estimate: GT with a yaw-rate bias of 0.01 deg per frame applied in the body frame.
  PoseMatrices raw_est;
  Trajectory est;
  for (size_t i = 0; i < gt.size(); ++i) {
    Eigen::Matrix4d B = Eigen::Matrix4d::Identity();
    B.topLeftCorner<3, 3>() = rotY(0.01 * kDeg * static_cast<double>(i));
    raw_est.push_back(raw[i] * B);
    est.push_back(gt[i] * SE3(B));
  }
  const KittiMetricResult a = kittiOdometryMetric(raw, raw_est);
  const KittiMetricResult b = kittiOdometryMetric(gt, est);
  ASSERT_EQ(a.num_segments, b.num_segments);
  EXPECT_GT(a.r_err_deg_per_100m, 0.1);
  EXPECT_NEAR(a.t_err_percent, b.t_err_percent, 1e-5 * a.t_err_percent);
  EXPECT_NEAR(a.r_err_deg_per_100m, b.r_err_deg_per_100m, 1e-5 * a.r_err_deg_per_100m);
}

// --- relative pose error -----------------------------------------------------------------------

// est_{i+1} = est_i (inv(G_i) G_{i+1}) D for a fixed D: every frame-to-frame error is
// (inv(G_i) G_{i+1})^-1 (inv(G_i) G_{i+1}) D = D, so the RMSEs are |t(D)| and angle(D).
TEST(Rpe, FrameToFrameRecoversAConstantMotionOffset) {
  RIW_REQUIRE_DATA("kitti-gt-poses/poses");
  const Trajectory gt = loadGt("07");
  const SE3 D = SE3::exp((Vector6d() << 0.02, -0.01, 0.05, 0.3 * kDeg, -0.2 * kDeg, 0.1 * kDeg).finished());
  Trajectory est{gt.front()};
  for (size_t i = 1; i < gt.size(); ++i) est.push_back(est.back() * (gt[i - 1].inverse() * gt[i]) * D);
  const RpeResult r = relativePoseErrorFrames(gt, est);
  EXPECT_EQ(r.num_pairs, static_cast<int>(gt.size()) - 1);
  EXPECT_NEAR(r.trans_rmse_m, D.translation().norm(), 1e-9);
  EXPECT_NEAR(r.rot_rmse_deg, rotationAngle(D.rotation()) / kDeg, 1e-8);
}

// Straight line, 1 m per frame; a pair over delta = 100 m spans 101 frames (101 m). With
// translations scaled by 1.01 each pair's error is 0.01 * 101 m; with the yaw-rate bias w per
// frame each pair's rotation error is 101 w. Pairs exist for the starts i <= N - 1 - 101.
TEST(Rpe, DistanceDeltaOnKnownOffsets) {
  const int frames = 500;
  const Trajectory gt = straightLine(frames, 1.0);
  const RpeResult s = relativePoseErrorDistance(gt, scaled(gt, 1.01), 100.0);
  EXPECT_EQ(s.num_pairs, frames - 101);
  EXPECT_NEAR(s.trans_rmse_m, 1.01, 1e-9);
  EXPECT_NEAR(s.rot_rmse_deg, 0.0, 1e-9);

  const double w = 0.02 * kDeg;
  Trajectory est{SE3()};
  for (int i = 1; i < frames; ++i) est.push_back(est.back() * SE3(rotY(w), Eigen::Vector3d(0, 0, 1)));
  const RpeResult y = relativePoseErrorDistance(gt, est, 100.0);
  EXPECT_NEAR(y.rot_rmse_deg, 101 * 0.02, 1e-9);
  const RpeResult f = relativePoseErrorFrames(gt, est);
  EXPECT_NEAR(f.rot_rmse_deg, 0.02, 1e-10);
  // RPE over 10 frames: each error is R_y(10 w): the frame delta is honoured.
  EXPECT_NEAR(relativePoseErrorFrames(gt, est, 10).rot_rmse_deg, 0.2, 1e-9);
}

// --- Umeyama alignment and ATE -----------------------------------------------------------------

std::vector<Eigen::Vector3d> randomPoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-50, 50);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), 0.2 * u(rng));
  return p;
}

TEST(Umeyama, RecoversAKnownSimilarityTransform) {
  const std::vector<Eigen::Vector3d> x = randomPoints(200, 3);
  Similarity3 truth;
  truth.scale = 2.5;
  truth.rotation = so3Exp(Eigen::Vector3d(0.3, -2.0, 0.7));
  truth.translation = Eigen::Vector3d(10, -20, 5);
  std::vector<Eigen::Vector3d> y;
  for (const auto& p : x) y.push_back(truth * p);

  const Similarity3 s = umeyamaAlignment(x, y, true);
  EXPECT_NEAR(s.scale, 2.5, 1e-12);
  EXPECT_LT((s.rotation - truth.rotation).norm(), 1e-12);
  EXPECT_LT((s.translation - truth.translation).norm(), 1e-10);

  // Without scale on rigidly moved points: the exact rigid motion, scale 1.
  std::vector<Eigen::Vector3d> z;
  for (const auto& p : x) z.push_back(truth.rotation * p + truth.translation);
  const Similarity3 r = umeyamaAlignment(x, z, false);
  EXPECT_EQ(r.scale, 1.0);
  EXPECT_LT((r.rotation - truth.rotation).norm(), 1e-12);
  EXPECT_LT((r.translation - truth.translation).norm(), 1e-10);
}

TEST(Umeyama, ReturnsARotationNeverAReflection) {
  const std::vector<Eigen::Vector3d> x = randomPoints(50, 5);
  std::vector<Eigen::Vector3d> mirrored;
  for (const auto& p : x) mirrored.emplace_back(-p.x(), p.y(), p.z());
  const Similarity3 s = umeyamaAlignment(x, mirrored, false);
  EXPECT_NEAR(s.rotation.determinant(), 1.0, 1e-12);
  EXPECT_LT((s.rotation * s.rotation.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(Umeyama, RejectsDegenerateInput) {
  const std::vector<Eigen::Vector3d> x = randomPoints(5, 7);
  EXPECT_THROW(umeyamaAlignment({}, {}, false), Error);
  EXPECT_THROW(umeyamaAlignment(x, randomPoints(4, 7), false), Error);
  const std::vector<Eigen::Vector3d> same(4, Eigen::Vector3d(1, 2, 3));
  EXPECT_THROW(umeyamaAlignment(same, same, true), Error);
  EXPECT_NO_THROW(umeyamaAlignment(same, same, false));
}

// Ground truth: the corners of a square of half-diagonal r, placed by T0. Estimate: the square
// scaled by s about its centre, placed by an unrelated T1. The best rigid alignment puts the
// centres and orientations on each other (Sigma_xy = s Sigma_xx is symmetric positive), leaving
// |1 - s| r at every corner: ATE_SE3 = |1 - s| r. Sim(3) removes the scale: ATE = 0, scale 1/s.
TEST(Ate, ScaledSquareHasClosedFormRigidResidual) {
  const double r = 10.0, s = 1.2;
  const SE3 T0 = SE3::exp((Vector6d() << 5, 1, -3, 0.1, 0.8, -0.2).finished());
  const SE3 T1 = SE3::exp((Vector6d() << -40, 7, 12, -0.9, 0.3, 1.4).finished());
  Trajectory gt, est;
  for (int k = 0; k < 4; ++k) {
    const double a = k * M_PI / 2;
    const Eigen::Vector3d corner(r * std::cos(a), 0.0, r * std::sin(a));
    gt.emplace_back(T0.quaternion(), T0 * corner);
    est.emplace_back(T1.quaternion(), T1 * (s * corner));
  }
  const AteResult rigid = absoluteTrajectoryError(gt, est, Alignment::SE3);
  EXPECT_NEAR(rigid.rmse_m, (s - 1) * r, 1e-10);
  EXPECT_NEAR(rigid.max_m, (s - 1) * r, 1e-10);
  const AteResult sim = absoluteTrajectoryError(gt, est, Alignment::Sim3);
  EXPECT_LT(sim.rmse_m, 1e-10);
  EXPECT_NEAR(sim.alignment.scale, 1 / s, 1e-12);
}

TEST(Ate, RealTrajectoryInAnotherFrameAndScale) {
  RIW_REQUIRE_DATA("kitti-gt-poses/poses");
  const Trajectory gt = loadGt("07");
  const SE3 T = SE3::exp((Vector6d() << 120.0, -4.0, 33.0, 0.2, -1.1, 0.4).finished());
  Trajectory rigid, similar;
  for (const SE3& G : gt) {
    rigid.push_back(T * G);
    similar.emplace_back((T * G).quaternion(), 0.8 * (T * G).translation());
  }
  EXPECT_LT(absoluteTrajectoryError(gt, rigid).rmse_m, 1e-9);
  EXPECT_GT(absoluteTrajectoryError(gt, similar).rmse_m, 1.0);
  const AteResult sim = absoluteTrajectoryError(gt, similar, Alignment::Sim3);
  EXPECT_LT(sim.rmse_m, 1e-9);
  EXPECT_NEAR(sim.alignment.scale, 1.25, 1e-12);
}

TEST(EvaluateTrajectory, FillsEveryMetric) {
  const Trajectory gt = straightLine(400, 1.0);
  TrajectoryEvalConfig config;
  config.with_sim3 = true;
  config.rpe_delta_m = 50;
  const TrajectoryEvaluation e = evaluateTrajectory(gt, scaled(gt, 1.01), config);
  EXPECT_NEAR(e.gt_length_m, 399.0, 1e-12);
  EXPECT_GT(e.kitti.num_segments, 0);
  EXPECT_NEAR(e.rpe_frame.trans_rmse_m, 0.01, 1e-12);
  EXPECT_NEAR(e.rpe_delta.trans_rmse_m, 0.01 * 51, 1e-10);
  EXPECT_GT(e.ate_se3.rmse_m, 0.1);
  EXPECT_LT(e.ate_sim3.rmse_m, 1e-9);
  EXPECT_NEAR(e.ate_sim3.alignment.scale, 1 / 1.01, 1e-12);
}

}  // namespace
}  // namespace riw::slam
