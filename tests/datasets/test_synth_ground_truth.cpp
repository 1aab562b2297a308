// Ground truth of a generated urban sequence, read back from the written KITTI files: moving
// car points fall inside their image masks, scan points projected with calib.txt hit the
// rendered objects (also across frames through poses/00.txt: the KITTI convention), and
// consecutive scans' static points agree under the ground-truth relative pose.
#include <gtest/gtest.h>
#include <riw/core/camera.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/synth/generator.hpp>
#include <riw/datasets/synth/sequence_writer.hpp>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <memory>

#include "test_support.hpp"

namespace {

using namespace riw;
using namespace riw::synth;

constexpr size_t kFrames = 5;

ScenarioConfig tinyUrban() {
  ScenarioConfig c;
  c.frames = kFrames;
  c.seed = 11;
  return c;
}

class SynthSequence : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    scene_ = new Scene(generateScene(tinyUrban()));
    SequenceOptions opt;
    opt.out_dir = dir_->path();
    opt.progress = false;
    opt.camera.noise_seed = 11;
    writeSequence(*scene_, opt);
  }
  static void TearDownTestSuite() {
    delete scene_;
    delete dir_;
  }
  static std::string seq(const std::string& rel) { return dir_->path() + "/sequences/00/" + rel; }
  static PointCloud scan(size_t i) {
    PointCloud c = kitti::readVelodyne(seq("velodyne/" + kitti::frameName(i) + ".bin"));
    c.label = kitti::readLabels(seq("labels/" + kitti::frameName(i) + ".label"), c.size());
    return c;
  }
  static cv::Mat mask(size_t i) { return cv::imread(seq("moving_masks_2/" + kitti::frameName(i) + ".png"), cv::IMREAD_UNCHANGED); }
  static std::optional<cv::Point> pixel(const KittiCalibration& calib, const Eigen::Vector3d& p_velo, const cv::Size& size) {
    const auto uv = calib.projectVelodyne(2, p_velo);
    if (!uv) return std::nullopt;
    const cv::Point px(static_cast<int>(std::lround(uv->x())), static_cast<int>(std::lround(uv->y())));
    if (px.x < 0 || px.y < 0 || px.x >= size.width || px.y >= size.height) return std::nullopt;
    if ((calib.T_cam_velo(2) * p_velo).z() < 0.5) return std::nullopt;
    return px;
  }
  static test::TempDir* dir_;
  static Scene* scene_;
};
test::TempDir* SynthSequence::dir_ = nullptr;
Scene* SynthSequence::scene_ = nullptr;

TEST_F(SynthSequence, WritesTheKittiLayout) {
  for (size_t i = 0; i < kFrames; ++i) {
    const std::string n = kitti::frameName(i);
    const cv::Mat img = cv::imread(seq("image_2/" + n + ".png"), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(img.cols, 1241);
    ASSERT_EQ(img.rows, 376);
    ASSERT_EQ(img.type(), CV_8UC3);
    const cv::Mat m = mask(i);
    ASSERT_EQ(m.type(), CV_16UC1);
    ASSERT_EQ(m.size(), img.size());
    const PointCloud c = scan(i);
    EXPECT_GT(c.size(), 90000u);
  }
  const KittiCalibration calib = KittiCalibration::load(seq("calib.txt"));
  EXPECT_NEAR(calib.P[2](0, 3), 4.538225e+01, 1e-9);
  EXPECT_NEAR(calib.T_cam0_velo.translation().z(), -2.921968648686e-01, 1e-9);
  const std::vector<double> times = kitti::readTimes(seq("times.txt"));
  ASSERT_EQ(times.size(), kFrames);
  EXPECT_NEAR(times[3] - times[2], 0.1, 1e-12);
  const std::vector<SE3> poses = kitti::readPoses(dir_->path() + "/poses/00.txt");
  ASSERT_EQ(poses.size(), kFrames);
  EXPECT_LT(poses[0].log().norm(), 1e-9);
  // Camera 0 at about 1.65 m: the ground (road) is 1.6-1.7 m below it (camera y is down).
  const Eigen::Vector3d cam0_in_velo = calib.T_cam0_velo.inverse().translation();
  EXPECT_NEAR(1.73 + cam0_in_velo.z(), 1.676, 0.01);
}

TEST_F(SynthSequence, EgoMotionIsPlausible) {
  const std::vector<SE3> poses = kitti::readPoses(dir_->path() + "/poses/00.txt");
  for (size_t i = 1; i < poses.size(); ++i) {
    const SE3 d = poses[i - 1].inverse() * poses[i];
    const double v = d.translation().norm() / 0.1;
    EXPECT_GT(v, 5.0);
    EXPECT_LT(v, 15.0);
    EXPECT_GT(d.translation().z(), 0.9 * d.translation().norm());  // KITTI: forward is camera +z
    EXPECT_LT(rotationAngle(d.rotation()) / 0.1, 0.6);             // yaw rate < 0.6 rad/s
  }
}

TEST_F(SynthSequence, MovingCarPointsFallInsideTheirMasks) {
  const KittiCalibration calib = KittiCalibration::load(seq("calib.txt"));
  size_t in_view = 0, inside = 0;
  for (size_t i = 0; i < kFrames; ++i) {
    const PointCloud c = scan(i);
    const cv::Mat m = mask(i);
    for (size_t k = 0; k < c.size(); ++k) {
      if (labelClass(c.label[k]) != cls::kMovingCar) continue;
      const auto px = pixel(calib, c.xyz[k].cast<double>(), m.size());
      if (!px) continue;
      ++in_view;
      inside += m.at<uint16_t>(*px) == labelInstance(c.label[k]) ? 1 : 0;
    }
  }
  ASSERT_GT(in_view, 200u) << "no moving car in view";
  EXPECT_GE(static_cast<double>(inside) / in_view, 0.95) << inside << " of " << in_view;
}

TEST_F(SynthSequence, ScanPointsHitTheRenderedObjectsAcrossFrames) {
  // Points of scan k go to the world with poses[k] * Tr and into image_2 of frame j with
  // poses[j]^-1: the rendered class there must match (static classes; moving cars move).
  const KittiCalibration calib = KittiCalibration::load(seq("calib.txt"));
  const std::vector<SE3> poses = kitti::readPoses(dir_->path() + "/poses/00.txt");
  SceneRenderer renderer(*scene_);
  CameraRenderOptions opt;
  opt.noise_seed = 11;
  for (const auto& kj : std::vector<std::pair<size_t, size_t>>{{0, 0}, {0, 4}, {4, 1}}) {
    const PointCloud c = scan(kj.first);
    const CameraFrame f = renderer.renderCamera(kj.second, Lighting(), opt);
    const SE3 T_j_k = calib.T_cam0_velo.inverse() * poses[kj.second].inverse() * poses[kj.first] * calib.T_cam0_velo;
    // Points hidden from camera j (seen by the LiDAR of frame k from elsewhere) are told apart
    // by the rendered depth; the visible ones must carry the rendered class and instance.
    size_t n = 0, visible = 0, same = 0, inst_n = 0, inst_same = 0;
    for (size_t k = 0; k < c.size(); ++k) {
      const uint16_t cl = labelClass(c.label[k]);
      if (cl == cls::kMovingCar && kj.first != kj.second) continue;
      const Eigen::Vector3d p = T_j_k * c.xyz[k].cast<double>();
      const auto px = pixel(calib, p, f.semantic.size());
      if (!px) continue;
      ++n;
      const double z = (calib.T_cam_velo(2) * p).z();
      if (std::abs(f.depth.at<float>(*px) - z) > 0.05 * z + 0.1) continue;
      ++visible;
      same += f.semantic.at<uint16_t>(*px) == cl ? 1 : 0;
      if (labelInstance(c.label[k]) != 0) {
        ++inst_n;
        inst_same += f.instance.at<uint16_t>(*px) == labelInstance(c.label[k]) ? 1 : 0;
      }
    }
    ASSERT_GT(n, 5000u) << "scan " << kj.first << " -> image " << kj.second;
    std::printf("scan %zu -> image %zu: %zu points in view, %.3f at the rendered depth, %.4f of those same class, "
                "%zu/%zu same instance\n",
                kj.first, kj.second, n, static_cast<double>(visible) / n, static_cast<double>(same) / visible, inst_same,
                inst_n);
    EXPECT_GE(static_cast<double>(visible) / n, 0.75) << "scan " << kj.first << " -> image " << kj.second;
    EXPECT_GE(static_cast<double>(same) / visible, 0.95) << "scan " << kj.first << " -> image " << kj.second;
    if (inst_n > 100) {
      EXPECT_GE(static_cast<double>(inst_same) / inst_n, 0.95);
    }
  }
}

TEST_F(SynthSequence, ConsecutiveStaticPointsAlignUnderTheGroundTruth) {
  const KittiCalibration calib = KittiCalibration::load(seq("calib.txt"));
  const std::vector<SE3> poses = kitti::readPoses(dir_->path() + "/poses/00.txt");
  SceneRenderer renderer(*scene_);
  for (size_t k = 0; k + 1 < kFrames; k += 2) {
    // Static points of scan k+1 in the velodyne frame of scan k.
    const SE3 T = calib.T_cam0_velo.inverse() * poses[k].inverse() * poses[k + 1] * calib.T_cam0_velo;
    const PointCloud c = scan(k + 1);
    renderer.setTime(scene_->frameTime(k));
    const SE3 velo_k = scene_->veloPose(k);
    std::vector<double> err;
    for (size_t i = 0; i < c.size(); i += 7) {
      const uint16_t cl = labelClass(c.label[i]);
      if (isMovingClass(cl) || cl == cls::kCar) continue;
      // Grass and foliage return from inside their volume (Material::lidar_penetration): far
      // behind their mesh along a grazing ray by design. Hard surfaces only.
      if (cl == cls::kVegetation || cl == cls::kTerrain) continue;
      const Eigen::Vector3d q = T * c.xyz[i].cast<double>();
      // Distance along the same direction to the surface seen from scan k's origin.
      const double r = renderer.castRay(velo_k.translation(), velo_k.rotation() * q.normalized(), 200.0);
      err.push_back(std::abs(r - q.norm()));
    }
    ASSERT_GT(err.size(), 5000u);
    std::sort(err.begin(), err.end());
    const double median = err[err.size() / 2], p90 = err[err.size() * 9 / 10];
    EXPECT_LT(median, 0.03) << "frame " << k;  // range noise 2 cm: median |n| ~ 1.3 cm
    EXPECT_LT(p90, 0.08) << "frame " << k;
  }
}

TEST_F(SynthSequence, SceneJsonPlacesEveryMovingCarOnItsPoints) {
  const nlohmann::json j = nlohmann::json::parse(test::readFile(seq("scene.json")));
  EXPECT_EQ(j["scenario"], "urban");
  EXPECT_EQ(j["ego"].size(), kFrames);
  const KittiCalibration calib = KittiCalibration::load(seq("calib.txt"));
  const std::vector<SE3> poses = kitti::readPoses(dir_->path() + "/poses/00.txt");
  // World frame of the JSON = the scene's; KITTI poses are relative to the first camera 0.
  const SE3 world_from_kitti = scene_->cameraPose(0, 0);
  size_t checked = 0;
  for (size_t f = 0; f < kFrames; f += 2) {
    const PointCloud c = scan(f);
    const SE3 world_from_velo = world_from_kitti * poses[f] * calib.T_cam0_velo;
    for (const auto& o : j["objects"]) {
      if (!o["moving"].get<bool>()) continue;
      const uint16_t id = o["instance_id"].get<uint16_t>();
      const auto& row = o["trajectory"][f];  // t, x, y, z, yaw, speed
      const Eigen::Vector3d centre(row[1].get<double>(), row[2].get<double>(), row[3].get<double>());
      const double yaw = row[4].get<double>();
      const Eigen::Vector3d half(o["half_extent"][0].get<double>(), o["half_extent"][1].get<double>(),
                                 o["half_extent"][2].get<double>());
      size_t pts = 0, inside = 0;
      for (size_t k = 0; k < c.size(); ++k) {
        if (labelInstance(c.label[k]) != id) continue;
        ++pts;
        const Eigen::Vector3d w = world_from_velo * c.xyz[k].cast<double>() - centre;
        const Eigen::Vector3d local(std::cos(yaw) * w.x() + std::sin(yaw) * w.y(), -std::sin(yaw) * w.x() + std::cos(yaw) * w.y(), w.z());
        inside += (std::abs(local.x()) < half.x() + 0.1 && std::abs(local.y()) < half.y() + 0.1 && local.z() > -0.1 &&
                   local.z() < 2 * half.z() + 0.1)
                      ? 1
                      : 0;
      }
      if (pts < 20) continue;
      ++checked;
      EXPECT_EQ(inside, pts) << "car " << id << " frame " << f;
    }
  }
  EXPECT_GT(checked, 0u);
}

}  // namespace
