// PCD and PLY files written by PCL itself in every encoding open as they are, ours open in PCL,
// and corrupt binary_compressed data is an error naming the file and line, not a crash.
#include <riw/core/error.hpp>
#include <riw/slam/map/point_file_io.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstring>

#include "test_support.hpp"

namespace riw::slam {
namespace {

using ::testing::HasSubstr;
using test::errorOf;

pcl::PointCloud<pcl::PointXYZI> pclCloud(size_t n) {
  pcl::PointCloud<pcl::PointXYZI> c;
  for (size_t i = 0; i < n; ++i) {
    pcl::PointXYZI p;
    p.x = 0.37f * static_cast<float>(i) - 40.f;
    p.y = 1.0f / static_cast<float>(i + 3);
    p.z = -1.7f + 0.001f * static_cast<float>(i % 17);
    p.intensity = 0.01f * static_cast<float>(i % 100);
    c.push_back(p);
  }
  c.sensor_origin_ = Eigen::Vector4f(1.5f, -2.f, 0.25f, 0.f);
  return c;
}

TEST(PclFiles, PcdWrittenByPclInEveryEncodingReadsBack) {
  test::TempDir dir;
  const pcl::PointCloud<pcl::PointXYZI> cloud = pclCloud(1000);
  pcl::PCDWriter writer;
  ASSERT_EQ(writer.writeASCII(dir.file("a.pcd"), cloud), 0);
  ASSERT_EQ(writer.writeBinary(dir.file("b.pcd"), cloud), 0);
  ASSERT_EQ(writer.writeBinaryCompressed(dir.file("c.pcd"), cloud), 0);
  for (const char* name : {"a.pcd", "b.pcd", "c.pcd"}) {
    const PcdFile f = readPcd(dir.file(name));
    ASSERT_EQ(f.cloud.size(), cloud.size()) << name;
    EXPECT_TRUE(f.has_intensity);
    const double tol = name[0] == 'a' ? 1e-5 : 0.0;  // PCL's ascii keeps 8 significant digits
    for (size_t i = 0; i < cloud.size(); ++i) {
      EXPECT_NEAR(f.cloud.xyz[i].x(), cloud[i].x, tol * 40) << name << " " << i;
      EXPECT_NEAR(f.cloud.xyz[i].y(), cloud[i].y, tol) << name << " " << i;
      EXPECT_NEAR(f.cloud.intensity[i], cloud[i].intensity, tol) << name << " " << i;
    }
    EXPECT_NEAR(f.viewpoint.translation().x(), 1.5, 1e-6) << name;
  }
  EXPECT_EQ(readPcd(dir.file("a.pcd")).encoding, "ascii");
  EXPECT_EQ(readPcd(dir.file("c.pcd")).encoding, "binary_compressed");
}

TEST(PclFiles, OrganisedCloudsWithInvalidPointsAndExtraFields) {
  // A 4 x 2 organised PointXYZRGBNormal cloud with PCL's invalid (NaN) points, as a depth camera
  // or DynamicMap_Benchmark's tools write it.
  pcl::PointCloud<pcl::PointXYZRGBNormal> cloud(4, 2);
  for (size_t i = 0; i < cloud.size(); ++i) {
    auto& p = cloud[i];
    p.x = static_cast<float>(i);
    p.y = 2.f;
    p.z = i % 3 == 0 ? std::numeric_limits<float>::quiet_NaN() : 1.f;
    p.normal_z = 1.f;
  }
  cloud.is_dense = false;
  test::TempDir dir;
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(dir.file("o.pcd"), cloud), 0);
  const PcdFile f = readPcd(dir.file("o.pcd"));
  EXPECT_EQ(f.cloud.size(), 5u);  // 0, 3, 6 are NaN
  EXPECT_EQ(f.non_finite_dropped, 3u);
  EXPECT_FALSE(f.has_intensity);
  EXPECT_EQ(f.cloud.xyz[0], Eigen::Vector3f(1, 2, 1));
}

TEST(PclFiles, OurPcdInEveryEncodingOpensInPcl) {
  test::TempDir dir;
  PointCloud cloud;
  for (int i = 0; i < 300; ++i) cloud.push({0.5f * i, -0.25f * i, 1.f}, 0.1f * (i % 10));
  for (const PcdEncoding encoding : {PcdEncoding::kBinary, PcdEncoding::kAscii, PcdEncoding::kBinaryCompressed}) {
    PcdWriteOptions options;
    options.encoding = encoding;
    options.comments = {"riwslam voxel_size 0.1"};
    options.viewpoint = SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1234.567891, 0, -0.5));
    writePcd(dir.file("m.pcd"), cloud, options);
    pcl::PointCloud<pcl::PointXYZI> loaded;
    ASSERT_EQ(pcl::io::loadPCDFile(dir.file("m.pcd"), loaded), 0) << static_cast<int>(encoding);
    ASSERT_EQ(loaded.size(), cloud.size());
    EXPECT_FLOAT_EQ(loaded[299].x, cloud.xyz[299].x());
    EXPECT_FLOAT_EQ(loaded[7].intensity, cloud.intensity[7]);
    const PcdFile back = readPcd(dir.file("m.pcd"));
    EXPECT_EQ(back.cloud.xyz, cloud.xyz);
    EXPECT_THAT(back.comments, ::testing::Contains("riwslam voxel_size 0.1"));
    // The viewpoint keeps 9 significant digits (PCL alone prints 6: 1234.57).
    EXPECT_NEAR(back.viewpoint.translation().x(), 1234.56789, 1e-5);
  }
  EXPECT_THROW(parsePcdEncoding("lzf"), Error);
  EXPECT_EQ(parsePcdEncoding("binary_compressed"), PcdEncoding::kBinaryCompressed);
}

TEST(PclFiles, PlyFromPclAndCloudCompareStyleHeaders) {
  test::TempDir dir;
  const pcl::PointCloud<pcl::PointXYZI> cloud = pclCloud(50);
  ASSERT_EQ(pcl::io::savePLYFileASCII(dir.file("a.ply"), cloud), 0);
  ASSERT_EQ(pcl::io::savePLYFileBinary(dir.file("b.ply"), cloud), 0);  // with PCL's camera element
  for (const char* name : {"a.ply", "b.ply"}) {
    const PointCloud f = readPly(dir.file(name));
    ASSERT_EQ(f.size(), cloud.size()) << name;
    EXPECT_NEAR(f.xyz[49].x(), cloud[49].x, 1e-4) << name;
    EXPECT_NEAR(f.intensity[10], cloud[10].intensity, 1e-6) << name;
  }
  // CloudCompare names intensity scalar_Intensity and writes obj_info lines.
  test::writeFile(dir.file("cc.ply"),
                  "ply\nformat ascii 1.0\ncomment Author: CloudCompare\nobj_info Generated by CloudCompare!\n"
                  "element vertex 2\nproperty double x\nproperty double y\nproperty double z\n"
                  "property float scalar_Intensity\nend_header\n1 2 3 0.5\n4 5 6 0.25\n");
  const PointCloud cc = readPly(dir.file("cc.ply"));
  ASSERT_EQ(cc.size(), 2u);
  EXPECT_EQ(cc.xyz[1], Eigen::Vector3f(4, 5, 6));
  EXPECT_EQ(cc.intensity[1], 0.25f);
  // Ours opens in PCL.
  PointCloud ours;
  ours.push({1, 2, 3}, 0.5f);
  writePly(dir.file("o.ply"), ours);
  pcl::PointCloud<pcl::PointXYZI> loaded;
  ASSERT_EQ(pcl::io::loadPLYFile(dir.file("o.ply"), loaded), 0);
  ASSERT_EQ(loaded.size(), 1u);
  EXPECT_EQ(loaded[0].z, 3.f);
  EXPECT_EQ(loaded[0].intensity, 0.5f);
}

TEST(PclFiles, CorruptCompressedDataIsAnErrorNotACrash) {
  test::TempDir dir;
  ASSERT_EQ(pcl::PCDWriter().writeBinaryCompressed(dir.file("c.pcd"), pclCloud(500)), 0);
  const std::string good = test::readFile(dir.file("c.pcd"));
  const size_t data = good.find("DATA binary_compressed\n") + std::strlen("DATA binary_compressed\n");
  // Truncated compressed bytes.
  test::writeFile(dir.file("t.pcd"), good.substr(0, good.size() - 10));
  EXPECT_THAT(errorOf([&] { readPcd(dir.file("t.pcd")); }), HasSubstr("t.pcd:12: binary_compressed data is truncated"));
  // An uncompressed size that does not match the points (PCL would size its buffer by it).
  std::string wrong = good;
  const uint32_t huge = 0xfffffff0u;
  std::memcpy(&wrong[data + 4], &huge, 4);
  test::writeFile(dir.file("u.pcd"), wrong);
  EXPECT_THAT(errorOf([&] { readPcd(dir.file("u.pcd")); }), HasSubstr("u.pcd:12: binary_compressed: uncompressed size"));
  // Garbage in the compressed stream itself: PCL's LZF decoder refuses it.
  std::string garbage = good;
  for (size_t i = data + 8; i < garbage.size(); ++i) garbage[i] = static_cast<char>(0xe0 | (i & 0x1f));
  test::writeFile(dir.file("g.pcd"), garbage);
  EXPECT_THAT(errorOf([&] { readPcd(dir.file("g.pcd")); }), HasSubstr("g.pcd"));
  // POINTS disagreeing with WIDTH x HEIGHT.
  test::writeFile(dir.file("w.pcd"), "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3\n");
  EXPECT_THAT(errorOf([&] { readPcd(dir.file("w.pcd")); }), HasSubstr("w.pcd: POINTS 3 differs from WIDTH x HEIGHT 2"));
}

}  // namespace
}  // namespace riw::slam
