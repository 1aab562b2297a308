// PCD / PLY writers and readers, voxel downsampling, the --map-out layout and the
// DynamicMap_Benchmark per-keyframe scan format.
#include <riw/core/error.hpp>
#include <riw/slam/map/map_exporter.hpp>
#include <riw/slam/map/map_fusion.hpp>
#include <riw/slam/map/point_file_io.hpp>
#include <riw/slam/map/voxel_grid.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "test_support.hpp"

namespace riw::slam {
namespace {

using ::testing::HasSubstr;
using test::errorOf;

PointCloud sampleCloud(size_t n) {
  PointCloud c;
  for (size_t i = 0; i < n; ++i)
    c.push({0.37f * static_cast<float>(i), -1.25f + 0.001f * static_cast<float>(i * i), 3.0f / static_cast<float>(i + 1)},
           0.01f * static_cast<float>(i));
  return c;
}

std::vector<std::string> headerLines(const std::string& bytes) {
  std::vector<std::string> lines;
  std::istringstream is(bytes);
  for (std::string line; std::getline(is, line);) {
    lines.push_back(line);
    if (line.rfind("DATA", 0) == 0) break;
  }
  return lines;
}

TEST(PcdIo, BinaryRoundTripKeepsPointsViewpointAndComments) {
  test::TempDir dir;
  const PointCloud cloud = sampleCloud(257);
  PcdWriteOptions options;
  options.viewpoint = SE3(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())),
                          Eigen::Vector3d(1.5, -2.25, 0.125));
  options.comments = {"riwslam voxel_size 0.1"};
  writePcd(dir.file("a.pcd"), cloud, options);
  const PcdFile file = readPcd(dir.file("a.pcd"));
  ASSERT_EQ(file.cloud.size(), cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_EQ(file.cloud.xyz[i], cloud.xyz[i]);
    EXPECT_EQ(file.cloud.intensity[i], cloud.intensity[i]);
  }
  EXPECT_TRUE(file.has_intensity);
  EXPECT_NEAR((file.viewpoint.translation() - options.viewpoint.translation()).norm(), 0, 1e-8);
  EXPECT_NEAR(file.viewpoint.quaternion().angularDistance(options.viewpoint.quaternion()), 0, 1e-7);
  EXPECT_THAT(file.comments, ::testing::Contains("riwslam voxel_size 0.1"));
  // Without intensity: 12 bytes per point.
  PcdWriteOptions xyz_only;
  xyz_only.intensity = false;
  writePcd(dir.file("b.pcd"), cloud, xyz_only);
  const PcdFile b = readPcd(dir.file("b.pcd"));
  EXPECT_FALSE(b.has_intensity);
  EXPECT_EQ(b.cloud.xyz, cloud.xyz);
  // Empty clouds round-trip too.
  writePcd(dir.file("empty.pcd"), PointCloud{});
  EXPECT_EQ(readPcd(dir.file("empty.pcd")).cloud.size(), 0u);
}

TEST(PcdIo, ReadsAsciiWithOtherFieldTypesAndDropsNaNs) {
  test::TempDir dir;
  test::writeFile(dir.file("a.pcd"),
                  "# .PCD v0.7 - Point Cloud Data file format\n"
                  "VERSION 0.7\nFIELDS label x y z rgb\nSIZE 2 8 8 8 4\nTYPE U F F F U\nCOUNT 1 1 1 1 1\n"
                  "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n"
                  "7 1.5 2.5 -3.5 255\n"
                  "8 nan 0 0 1\n"
                  "9 -1e2 0.25 4 0\n");
  const PcdFile f = readPcd(dir.file("a.pcd"));
  ASSERT_EQ(f.cloud.size(), 2u);
  EXPECT_EQ(f.non_finite_dropped, 1u);
  EXPECT_EQ(f.cloud.xyz[0], Eigen::Vector3f(1.5f, 2.5f, -3.5f));
  EXPECT_EQ(f.cloud.xyz[1], Eigen::Vector3f(-100.f, 0.25f, 4.f));
  EXPECT_FALSE(f.has_intensity);
}

TEST(PcdIo, BinaryWithMixedTypesMatchesPclLayout) {
  // FIELDS x y z intensity ring (F4 F4 F4 F4 U2): 18 bytes per point, packed as PCL writes them.
  test::TempDir dir;
  std::string bytes = "VERSION .7\nFIELDS x y z intensity ring\nSIZE 4 4 4 4 2\nTYPE F F F F U\nCOUNT 1 1 1 1 1\n"
                      "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n";
  const float v[2][4] = {{1, 2, 3, 0.5f}, {-4, 5.5f, 6, 0.25f}};
  for (int i = 0; i < 2; ++i) {
    bytes.append(reinterpret_cast<const char*>(v[i]), 16);
    const uint16_t ring = static_cast<uint16_t>(i + 10);
    bytes.append(reinterpret_cast<const char*>(&ring), 2);
  }
  test::writeFile(dir.file("m.pcd"), bytes);
  const PcdFile f = readPcd(dir.file("m.pcd"));
  ASSERT_EQ(f.cloud.size(), 2u);
  EXPECT_EQ(f.cloud.xyz[1], Eigen::Vector3f(-4, 5.5f, 6));
  EXPECT_EQ(f.cloud.intensity[1], 0.25f);
}

TEST(PcdIo, BadFilesGiveOneLineErrorsNamingFileAndLine) {
  test::TempDir dir;
  EXPECT_THAT(errorOf([&] { readPcd(dir.file("missing.pcd")); }), HasSubstr("missing.pcd"));
  test::writeFile(dir.file("w.pcd"), "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH abc\nDATA ascii\n");
  EXPECT_THAT(errorOf([&] { readPcd(dir.file("w.pcd")); }), HasSubstr("w.pcd:5:"));
  writePcd(dir.file("t.pcd"), sampleCloud(10));
  std::string full = test::readFile(dir.file("t.pcd"));
  test::writeFile(dir.file("t.pcd"), full.substr(0, full.size() - 5));
  EXPECT_THAT(errorOf([&] { readPcd(dir.file("t.pcd")); }), HasSubstr("truncated"));
  test::writeFile(dir.file("c.pcd"), "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA binary_compressed\n");
  EXPECT_THAT(errorOf([&] { readPcd(dir.file("c.pcd")); }), HasSubstr("c.pcd:6: binary_compressed data has no size words"));
  test::writeFile(dir.file("n.pcd"), "FIELDS a b\nSIZE 4 4\nTYPE F F\nPOINTS 0\nDATA ascii\n");
  EXPECT_THAT(errorOf([&] { readPcd(dir.file("n.pcd")); }), HasSubstr("lacks x, y or z"));
  test::writeFile(dir.file("a.pcd"), "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 2\nDATA ascii\n1 2 3\n1 2\n");
  EXPECT_THAT(errorOf([&] { readPcd(dir.file("a.pcd")); }), HasSubstr("a.pcd:7: expected 3 values"));
}

TEST(PcdIo, BlankHeaderLinesHugeCountsAndLongNumbersAreErrorsNotCrashes) {
  test::TempDir dir;
  // A header line of blanks only is skipped (it once read the first word of an empty list).
  test::writeFile(dir.file("b.pcd"), "VERSION 0.7\n   \t \nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n");
  ASSERT_EQ(readPcd(dir.file("b.pcd")).cloud.size(), 1u);
  // A bogus POINTS count: "truncated" with the file named, no allocation for it (bad_alloc
  // before), also where points * stride would overflow 64 bits.
  for (const char* points : {"100000000000", "1152921504606846976"}) {
    test::writeFile(dir.file("p.pcd"), std::string("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS ") + points + "\nDATA binary\n0123");
    EXPECT_THAT(errorOf([&] { readPcd(dir.file("p.pcd")); }), HasSubstr(dir.file("p.pcd") + ": binary data is truncated")) << points;
    test::writeFile(dir.file("q.pcd"), std::string("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS ") + points + "\nDATA ascii\n1 2 3\n");
    EXPECT_THAT(errorOf([&] { readPcd(dir.file("q.pcd")); }), HasSubstr("ascii data ends after 1 of")) << points;
  }
  // Numbers past 2^64 (stoull threw out_of_range without the file), a zero or huge COUNT,
  // WIDTH x HEIGHT overflowing.
  test::writeFile(dir.file("l.pcd"), "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 99999999999999999999999\nDATA ascii\n");
  EXPECT_THAT(errorOf([&] { readPcd(dir.file("l.pcd")); }), HasSubstr("l.pcd:4: POINTS expects one integer"));
  test::writeFile(dir.file("k.pcd"), "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 0 1\nPOINTS 1\nDATA ascii\n");
  EXPECT_THAT(errorOf([&] { readPcd(dir.file("k.pcd")); }), HasSubstr("k.pcd:4: COUNT expects integers in [1, 1048576]"));
  test::writeFile(dir.file("s.pcd"), "FIELDS x y z\nSIZE 4 4 99999999999\nTYPE F F F\nPOINTS 1\nDATA ascii\n");
  EXPECT_THAT(errorOf([&] { readPcd(dir.file("s.pcd")); }), HasSubstr("s.pcd:2: SIZE expects integers"));
  test::writeFile(dir.file("o.pcd"), "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 4294967296\nHEIGHT 4294967296\nDATA binary\n");
  EXPECT_THAT(errorOf([&] { readPcd(dir.file("o.pcd")); }), HasSubstr("o.pcd: WIDTH x HEIGHT overflows"));
}

TEST(PlyIo, HugeVertexCountsAreTruncationErrors) {
  test::TempDir dir;
  for (const char* binary : {"binary_little_endian", "ascii"}) {
    test::writeFile(dir.file("h.ply"), std::string("ply\nformat ") + binary +
                                           " 1.0\nelement vertex 1152921504606846976\nproperty float x\nproperty float y\n"
                                           "property float z\nend_header\n0 0 0\n");
    const std::string e = errorOf([&] { readPly(dir.file("h.ply")); });
    EXPECT_THAT(e, HasSubstr(dir.file("h.ply"))) << binary;
    EXPECT_THAT(e, ::testing::AnyOf(HasSubstr("truncated"), HasSubstr("ascii data ends after 1 of"))) << binary;
  }
}

TEST(PlyIo, BinaryRoundTripAndAsciiFiles) {
  test::TempDir dir;
  const PointCloud cloud = sampleCloud(100);
  writePly(dir.file("a.ply"), cloud);
  const PointCloud back = readPly(dir.file("a.ply"));
  EXPECT_EQ(back.xyz, cloud.xyz);
  EXPECT_EQ(back.intensity, cloud.intensity);
  EXPECT_EQ(readPointFile(dir.file("a.ply")).size(), 100u);

  test::writeFile(dir.file("b.ply"),
                  "ply\nformat ascii 1.0\ncomment hand written\nelement vertex 2\nproperty double x\n"
                  "property double y\nproperty double z\nproperty uchar red\nelement face 0\n"
                  "property list uchar int vertex_indices\nend_header\n1 2 3 255\n-1 -2 -3.5 0\n");
  const PointCloud b = readPly(dir.file("b.ply"));
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b.xyz[1], Eigen::Vector3f(-1, -2, -3.5f));
  test::writeFile(dir.file("c.ply"), "ply\nformat binary_middle_endian 1.0\nend_header\n");
  EXPECT_THAT(errorOf([&] { readPly(dir.file("c.ply")); }), HasSubstr("c.ply:2: unsupported PLY format"));
  // Big-endian binary (older tools write it): PCL swaps the bytes.
  std::string be = "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                   "property float z\nend_header\n";
  for (const float v : {1.5f, -2.f, 4.25f}) {
    uint32_t bits = 0;
    std::memcpy(&bits, &v, 4);
    for (int k = 3; k >= 0; --k) be.push_back(static_cast<char>((bits >> (8 * k)) & 0xff));
  }
  test::writeFile(dir.file("be.ply"), be);
  const PointCloud big = readPly(dir.file("be.ply"));
  ASSERT_EQ(big.size(), 1u);
  EXPECT_EQ(big.xyz[0], Eigen::Vector3f(1.5f, -2.f, 4.25f));
  EXPECT_THAT(errorOf([&] { readPointFile(dir.file("x.xyz")); }), HasSubstr("x.xyz"));
}

TEST(VoxelGrid, DownsamplesToCentroidsAndDropsNaNs) {
  PointCloud c;
  c.push({0.01f, 0.01f, 0.01f}, 1.f);
  c.push({0.09f, 0.05f, 0.03f}, 3.f);  // same 0.1 m voxel
  c.push({-0.05f, 0.05f, 0.05f}, 5.f);  // x < 0: another voxel
  c.push({std::nanf(""), 0.f, 0.f}, 0.f);
  const PointCloud d = voxelDownsample(c, 0.1);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_TRUE(d.xyz[0].isApprox(Eigen::Vector3f(0.05f, 0.03f, 0.02f)));
  EXPECT_FLOAT_EQ(d.intensity[0], 2.f);
  EXPECT_EQ(d.xyz[1], c.xyz[2]);
  VoxelHashMap map(4);
  for (uint32_t i = 0; i < 1000; ++i) EXPECT_EQ(map.insert(packVoxelKey({int32_t(i), -int32_t(i), 7}), i), i);
  EXPECT_EQ(map.size(), 1000u);
  EXPECT_EQ(map.find(packVoxelKey({500, -500, 7})), 500u);
  EXPECT_EQ(map.find(packVoxelKey({500, 500, 7})), VoxelHashMap::kNone);
}

TEST(BenchmarkExport, KeyframeScanHasTheDynamicMapBenchmarkLayout) {
  test::TempDir dir;
  const MapExporter exporter(dir.path());
  PointCloud scan;
  scan.push({1.f, 0.f, 0.f}, 0.5f);
  scan.push({0.f, 2.f, -1.f}, 0.75f);
  scan.push(Eigen::Vector3f(std::nanf(""), 0.f, 0.f), 0.f);  // invalid points are not written
  const SE3 pose(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(10, 20, 1));
  const std::string path = exporter.writeKeyframeScan(42, scan, pose);
  EXPECT_EQ(path, dir.path() + "/pcd/000042.pcd");
  const std::string bytes = test::readFile(path);
  const std::vector<std::string> h = headerLines(bytes);
  const std::vector<std::string> expected = {"# .PCD v0.7 - Point Cloud Data file format",
                                             "VERSION 0.7",
                                             "FIELDS x y z intensity",
                                             "SIZE 4 4 4 4",
                                             "TYPE F F F F",
                                             "COUNT 1 1 1 1",
                                             "WIDTH 2",
                                             "HEIGHT 1",
                                             "VIEWPOINT 10 20 1 0.707106781 0 0 0.707106781",
                                             "POINTS 2",
                                             "DATA binary"};
  EXPECT_EQ(h, expected);
  size_t header_size = 0;
  for (const auto& line : h) header_size += line.size() + 1;
  EXPECT_EQ(bytes.size(), header_size + 2 * 16);
  // World frame: R_z(90 deg) * (1, 0, 0) + (10, 20, 1) = (10, 21, 1).
  float p[4];
  std::memcpy(p, bytes.data() + header_size, 16);
  EXPECT_NEAR(p[0], 10.f, 1e-5);
  EXPECT_NEAR(p[1], 21.f, 1e-5);
  EXPECT_NEAR(p[2], 1.f, 1e-5);
  EXPECT_EQ(p[3], 0.5f);
  const PcdFile back = readPcd(path);
  EXPECT_NEAR(back.viewpoint.quaternion().angularDistance(pose.quaternion()), 0, 1e-7);
}

TEST(BenchmarkExport, ANewRunReplacesTheScansOfThePreviousOne) {
  test::TempDir dir;
  PointCloud scan;
  scan.push({1.f, 0.f, 0.f}, 0.5f);
  MapExporter(dir.path()).writeKeyframeScan(7, scan, SE3());
  MapExporter(dir.path()).writeKeyframeScan(9, scan, SE3());
  test::writeFile(dir.path() + "/pcd/notes.txt", "mine");
  EXPECT_EQ(MapLayout::scanFrames(dir.path() + "/pcd"), (std::vector<size_t>{9}));
  const MapExporter again(dir.path());
  EXPECT_TRUE(MapLayout::scanFrames(dir.path() + "/pcd").empty());
  EXPECT_EQ(test::readFile(dir.path() + "/pcd/notes.txt"), "mine");  // only our NNNNNN.pcd go
  EXPECT_TRUE(MapLayout::scanFrames(dir.path() + "/nowhere").empty());
}

TEST(BenchmarkExport, KittiPosesBecomeVelodyneWorldPoses) {
  // T_velo0_velo_i = Tr^-1 T_world_cam0 Tr: for frame 0 (identity) it is the identity, and a
  // camera moving 5 m along its z (forward) moves the velodyne 5 m along its x.
  Eigen::Matrix3d R;
  R << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  const SE3 Tr(R, Eigen::Vector3d(0.1, -0.2, 0.3));
  EXPECT_NEAR(kittiVelodyneWorldPose(SE3(), Tr).log().norm(), 0, 1e-12);
  const SE3 forward(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 5));
  const SE3 v = kittiVelodyneWorldPose(forward, Tr);
  EXPECT_NEAR((v.translation() - Eigen::Vector3d(5, 0, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR(rotationAngle(v.rotation()), 0, 1e-12);
}

TEST(MapExport, WritesEveryFileOfTheLayout) {
  test::TempDir dir;
  MapFusionConfig config;
  config.min_range = 0.5;
  config.ground_without_rays = false;
  MapFusion fusion(config);
  PointCloud wall;
  for (float y = -3.f; y <= 3.f; y += 0.05f)
    for (float z = 0.f; z <= 2.f; z += 0.05f) wall.push({10.f, y, z}, 1.f);
  fusion.insertWorld(wall, Eigen::Vector3d(0, 0, 1));
  PointCloud removed;
  removed.push({5.f, 0.f, 1.f}, 0.f);
  TopViewConfig view;
  view.up_axis = "z";
  MapExportConfig export_config;
  export_config.view = view;
  const MapExporter exporter(dir.path() + "/out", export_config);
  const MapExportSummary s = exporter.writeMaps(fusion, removed);
  const std::string out = dir.path() + "/out";
  for (const std::string& f : {MapLayout::cleanedPcd(out), MapLayout::cleanedPly(out), MapLayout::accumulatedPcd(out),
                               MapLayout::octomap(out), MapLayout::removedPcd(out), MapLayout::topView(out)})
    EXPECT_TRUE(std::filesystem::is_regular_file(f)) << f;
  const PcdFile cleaned = readPcd(MapLayout::cleanedPcd(out));
  EXPECT_EQ(cleaned.cloud.size(), s.cleaned_points);
  EXPECT_EQ(cleaned.cloud.size(), fusion.cleanedMap().size());
  EXPECT_THAT(cleaned.comments, ::testing::Contains("riwslam voxel_size 0.1"));
  EXPECT_EQ(readPly(MapLayout::cleanedPly(out)).size(), s.cleaned_points);
  EXPECT_EQ(readPcd(MapLayout::removedPcd(out)).cloud.xyz, removed.xyz);
  const cv::Mat png = cv::imread(MapLayout::topView(out), cv::IMREAD_COLOR);
  ASSERT_FALSE(png.empty());
  // Red (removed) pixels exist; no leftover temporary files.
  cv::Mat red;
  cv::inRange(png, cv::Scalar(0, 0, 200), cv::Scalar(80, 80, 255), red);
  EXPECT_GT(cv::countNonZero(red), 0);
  for (const auto& e : std::filesystem::directory_iterator(out))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
}

}  // namespace
}  // namespace riw::slam
