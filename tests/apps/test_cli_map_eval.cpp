// `riwslam map-eval` end to end on a constructed labelled sequence with known SA / DA, on the
// real kitti-mini data, and on bad input.
#include <riw/core/camera.hpp>
#include <riw/datasets/kitti_io.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <sstream>

#include "test_support.hpp"

namespace riw {
namespace {

using test::runCli;
using test::TempDir;

KittiCalibration calibration() {
  KittiCalibration c;
  Matrix34d P = Matrix34d::Zero();
  P(0, 0) = 700, P(1, 1) = 700, P(0, 2) = 600, P(1, 2) = 180, P(2, 2) = 1;
  for (auto& p : c.P) p = P;
  Eigen::Matrix3d R;
  R << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  c.T_cam0_velo = SE3(R, Eigen::Vector3d(0.02, -0.07, -0.27));
  return c;
}

// World (camera 0 of frame 0) positions: 100 static points and 50 moving ones on 1 m grids,
// at the centres of 0.5 m voxels.
Eigen::Vector3d worldPoint(int i) {
  const Eigen::Vector3d centre(0.25, 0.25, 0.25);
  return centre + (i < 100 ? Eigen::Vector3d(i % 10 - 5.0, 1.0, 5.0 + i / 10)
                           : Eigen::Vector3d((i - 100) % 10 - 5.0, 0.5, 20.0 + (i - 100) / 10));
}

struct Sequence {
  std::string dir, poses;
};

// Two frames (the camera moves 1 m forward) that both see all 150 points: the raw ground truth
// has 200 static and 100 moving points.
Sequence writeSequence(const TempDir& tmp) {
  const KittiCalibration calib = calibration();
  Sequence s{tmp.path() + "/sequences/07", tmp.path() + "/poses/07.txt"};
  calib.save(s.dir + "/calib.txt");
  std::vector<SE3> poses = {SE3(), SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 1))};
  kitti::writePoses(s.poses, poses);
  for (size_t f = 0; f < poses.size(); ++f) {
    // The map's world is the first frame's velodyne frame (riwslam's maps, the benchmark's).
    const SE3 T_velo_world = (calib.T_cam0_velo.inverse() * poses[f] * calib.T_cam0_velo).inverse();
    PointCloud scan;
    std::vector<uint32_t> labels;
    for (int i = 0; i < 150; ++i) {
      scan.push((T_velo_world * worldPoint(i)).cast<float>(), 0.3f);
      labels.push_back(i < 100 ? makeLabel(48, 0) : makeLabel(252, 1 + i % 3));
    }
    kitti::writeVelodyne(s.dir + "/velodyne/" + kitti::frameName(f) + ".bin", scan);
    kitti::writeLabels(s.dir + "/labels/" + kitti::frameName(f) + ".label", labels);
  }
  return s;
}

// An ascii PCD map holding 90 of the static points and 5 of the moving ones, 2 cm off.
std::string writeMap(const TempDir& tmp, const std::string& comment = "") {
  std::vector<int> keep;
  for (int i = 0; i < 90; ++i) keep.push_back(i);
  for (int i = 100; i < 105; ++i) keep.push_back(i);
  std::ostringstream out;
  out << "# .PCD v0.7\n" << comment << "VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
      << "WIDTH " << keep.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << keep.size() << "\nDATA ascii\n";
  for (int i : keep) {
    const Eigen::Vector3d p = worldPoint(i) + Eigen::Vector3d(0.02, 0.0, -0.01);
    out << p.x() << " " << p.y() << " " << p.z() << " 1\n";
  }
  const std::string path = tmp.file("map.pcd");
  test::writeFile(path, out.str());
  return path;
}

TEST(CliMapEval, ConstructedSequenceGivesKnownScores) {
  TempDir tmp;
  const Sequence s = writeSequence(tmp);
  const std::string map = writeMap(tmp);
  const auto r = runCli("map-eval --map " + map + " --sequence " + s.dir + " --poses " + s.poses + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["gt_static"], 200);
  EXPECT_EQ(j["gt_dynamic"], 100);
  EXPECT_EQ(j["static_kept"], 180);
  EXPECT_EQ(j["dynamic_removed"], 90);
  EXPECT_NEAR(j["SA"].get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(j["DA"].get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(j["AA"].get<double>(), 90.0, 1e-9);
  EXPECT_EQ(j["frames_used"], 2);
  EXPECT_EQ(j["voxel_m"], 0.0);

  // The table says the same; a 1 cm tolerance keeps nothing (the map is 2.2 cm off).
  const auto table = runCli("map-eval --map " + map + " --sequence " + s.dir + " --poses " + s.poses);
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("SA  90.00 %"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("DA  90.00 %"), std::string::npos) << table.out;
  const auto tight =
      runCli("map-eval --map " + map + " --sequence " + s.dir + " --poses " + s.poses + " --tolerance 0.01 --json");
  ASSERT_EQ(tight.exit_code, 0) << tight.err;
  EXPECT_NEAR(nlohmann::json::parse(tight.out)["SA"].get<double>(), 0.0, 1e-9);
}

TEST(CliMapEval, VoxelSizeComesFromTheMapHeaderAndGroundTruthExports) {
  TempDir tmp;
  const Sequence s = writeSequence(tmp);
  const std::string map = writeMap(tmp, "# riwslam voxel_size 0.5\n");
  const std::string gt = tmp.file("gt_cloud.pcd");
  const auto r =
      runCli("map-eval --map " + map + " --sequence " + s.dir + " --poses " + s.poses + " --json --export-gt " + gt);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["voxel_m"], 0.5);
  EXPECT_EQ(j["gt_static"], 200);  // still counted point-wise
  EXPECT_EQ(j["gt_dynamic"], 100);
  EXPECT_EQ(j["static_kept"], 180);
  EXPECT_NEAR(j["SA"].get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(j["DA"].get<double>(), 90.0, 1e-9);
  EXPECT_TRUE(std::filesystem::is_regular_file(gt));
  // The exported ground truth scored against itself: everything kept.
  const auto self = runCli("map-eval --map " + gt + " --sequence " + s.dir + " --poses " + s.poses + " --voxel 0.5 --json");
  ASSERT_EQ(self.exit_code, 0) << self.err;
  EXPECT_NEAR(nlohmann::json::parse(self.out)["SA"].get<double>(), 100.0, 1e-9);
  EXPECT_NEAR(nlohmann::json::parse(self.out)["DA"].get<double>(), 0.0, 1e-9);
}

TEST(CliMapEval, BadInputNamesTheFile) {
  TempDir tmp;
  const Sequence s = writeSequence(tmp);
  const std::string map = writeMap(tmp);
  auto missing = runCli("map-eval --map " + tmp.file("nope.pcd") + " --sequence " + s.dir + " --poses " + s.poses);
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("nope.pcd: map file not found"), std::string::npos) << missing.err;

  test::writeFile(tmp.file("bad.pcd"), "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nDATA ascii\n");
  auto bad = runCli("map-eval --map " + tmp.file("bad.pcd") + " --sequence " + s.dir + " --poses " + s.poses);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("bad.pcd:4: TYPE must be F, U or I"), std::string::npos) << bad.err;

  test::writeFile(tmp.file("short.txt"), "1 0 0 0 0 1 0 0 0 0 1 0\n");
  auto poses = runCli("map-eval --map " + map + " --sequence " + s.dir + " --poses " + tmp.file("short.txt"));
  EXPECT_EQ(poses.exit_code, 1);
  EXPECT_NE(poses.err.find("short.txt: has 1 poses; frame 1 needs one"), std::string::npos) << poses.err;
  // Poses for the scored frames suffice: frame 0 sees 100 static and 50 moving points.
  auto first = runCli("map-eval --map " + map + " --sequence " + s.dir + " --poses " + tmp.file("short.txt") +
                      " --frames 1 --json");
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const nlohmann::json j = nlohmann::json::parse(first.out);
  EXPECT_EQ(j["frames_used"], 1);
  EXPECT_EQ(j["gt_static"], 100);
  EXPECT_EQ(j["gt_dynamic"], 50);
  EXPECT_NEAR(j["SA"].get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(j["DA"].get<double>(), 90.0, 1e-9);
  test::writeFile(tmp.file("long.txt"), "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 0\n");
  auto extra = runCli("map-eval --map " + map + " --sequence " + s.dir + " --poses " + tmp.file("long.txt"));
  EXPECT_EQ(extra.exit_code, 1);
  EXPECT_NE(extra.err.find("long.txt: has 3 poses for 2 frames"), std::string::npos) << extra.err;

  std::filesystem::remove(s.dir + "/labels/000001.label");
  auto labels = runCli("map-eval --map " + map + " --sequence " + s.dir + " --poses " + s.poses);
  EXPECT_EQ(labels.exit_code, 1);
  EXPECT_NE(labels.err.find("000001.label"), std::string::npos) << labels.err;

  auto usage = runCli("map-eval --map " + map);
  EXPECT_EQ(usage.exit_code, 2);
}

TEST(CliMapEval, RealKittiMiniScansScoredAgainstThemselves) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/07", "kitti-mini/poses/07.txt");
  // The labelled scans of frames 0-1 exported as a map and scored against the same frames: all
  // static and all moving points are kept (SA 100 %, DA 0 %).
  TempDir tmp;
  const std::string seq = test::sharedData("kitti-mini/sequences/07");
  const std::string poses = test::sharedData("kitti-mini/poses/07.txt");
  const std::string gt = tmp.file("gt.pcd");
  // --frames 2 uses the first two frames of the 10-frame sequence.
  const auto exported = runCli("map-eval --map " + writeMap(tmp) + " --sequence " + seq + " --poses " + poses +
                               " --frames 2 --voxel 0.1 --export-gt " + gt + " --json");
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  const auto self = runCli("map-eval --map " + gt + " --sequence " + seq + " --poses " + poses + " --frames 2 --voxel 0.1 --json");
  ASSERT_EQ(self.exit_code, 0) << self.err;
  const nlohmann::json j = nlohmann::json::parse(self.out);
  EXPECT_GT(j["gt_static"].get<int>(), 50000);
  EXPECT_GT(j["gt_dynamic"].get<int>(), 50);
  EXPECT_NEAR(j["SA"].get<double>(), 100.0, 1e-9);
  EXPECT_NEAR(j["DA"].get<double>(), 0.0, 1e-9);
}

}  // namespace
}  // namespace riw
