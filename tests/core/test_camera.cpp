// Pinhole camera and KITTI calibration: projection against hand-computed values from the real
// calib.txt of KITTI odometry sequence 07, back-projection, calib.txt parse errors and round trip.
#include <riw/core/camera.hpp>
#include <riw/core/error.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "test_support.hpp"

namespace riw {
namespace {

using ::testing::HasSubstr;
using test::TempDir;

// The sequence-07 calibration's P2 and Tr (as in kitti-mini/sequences/07/calib.txt), written by
// the test itself so that it needs no real data; P0, P1, P3 are P2 without its offset.
std::string calib07(const TempDir& dir) {
  const std::string p = "707.0912 0 601.8873 0 0 707.0912 183.1104 0 0 0 1 0";
  test::writeFile(dir.file("calib.txt"),
                  "P0: " + p + "\nP1: " + p + "\nP2: 707.0912 0 601.8873 46.88783 0 707.0912 183.1104 0.1178601 0 0 1 0.006203223\n"
                  "P3: " + p + "\nTr: -1.857739385241e-03 -9.999659513510e-01 -8.039975204516e-03 -4.784029760483e-03 "
                  "-6.481465826011e-03 8.051860151134e-03 -9.999466081774e-01 -7.337429464231e-02 "
                  "9.999773098287e-01 -1.805528627661e-03 -6.496203536139e-03 -3.339968064433e-01\n");
  return dir.file("calib.txt");
}

// The sequence-07 calibration:
//   P2: 707.0912 0 601.8873 46.88783 | 0 707.0912 183.1104 0.1178601 | 0 0 1 0.006203223
//   Tr: -1.857739385241e-03 -9.999659513510e-01 -8.039975204516e-03 -4.784029760483e-03
//       -6.481465826011e-03  8.051860151134e-03 -9.999466081774e-01 -7.337429464231e-02
//        9.999773098287e-01 -1.805528627661e-03 -6.496203536139e-03 -3.339968064433e-01
TEST(KittiCalibration, ProjectsVelodynePointsAsComputedByHand) {
  const TempDir dir;
  const KittiCalibration calib = KittiCalibration::load(calib07(dir));

  // Point A, velodyne (10, 2, -1): camera 0 = Tr * [p; 1]
  //   x = -0.01857739385 - 1.99993190270 + 0.00803997520 - 0.00478402976 = -2.015253351110
  //   y = -0.06481465826 + 0.01610372030 + 0.99994660818 - 0.07337429464 =  0.877861375577
  //   z =  9.99977309829 - 0.00361105726 + 0.00649620354 - 0.33399680644 =  9.668661438125
  // P2 * [x y z 1]:
  //   h0 = 707.0912 * -2.015253351110 + 601.8873 * 9.668661438125 + 46.88783 = 4441.364447266
  //   h1 = 707.0912 *  0.877861375577 + 183.1104 * 9.668661438125 + 0.1178601 = 2391.278376990
  //   h2 = 9.668661438125 + 0.006203223 = 9.674864661
  //   (u, v) = (4441.364447266 / 9.674864661, 2391.278376990 / 9.674864661) = (459.062178, 247.164013)
  const auto a = calib.projectVelodyne(2, Eigen::Vector3d(10, 2, -1));
  ASSERT_TRUE(a.has_value());
  EXPECT_NEAR(a->x(), 459.062178, 1e-3);
  EXPECT_NEAR(a->y(), 247.164013, 1e-3);

  // Point B, velodyne (20, -3, 0.5): camera 0 = (2.953939048985, -0.727132495705, 19.667717874246)
  //   h0 = 707.0912 * 2.953939048985 + 601.8873 * 19.667717874246 + 46.88783 = 13973.341745365
  //   h1 = 707.0912 * -0.727132495705 + 183.1104 * 19.667717874246 + 0.1178601 = 3087.332558193
  //   h2 = 19.667717874246 + 0.006203223 = 19.673921097  ->  (u, v) = (710.246914, 156.925127)
  const auto b = calib.projectVelodyne(2, Eigen::Vector3d(20, -3, 0.5));
  ASSERT_TRUE(b.has_value());
  EXPECT_NEAR(b->x(), 710.246914, 1e-3);
  EXPECT_NEAR(b->y(), 156.925127, 1e-3);

  // Behind the vehicle: camera-0 depth ~ -5.33 < 0, so no projection.
  EXPECT_FALSE(calib.projectVelodyne(2, Eigen::Vector3d(-5, 0, 0)).has_value());
}

TEST(KittiCalibration, CameraTwoOffsetIsKInverseTimesFourthColumn) {
  const TempDir dir;
  const KittiCalibration calib = KittiCalibration::load(calib07(dir));
  // t = K^-1 P2[:,3]: tz = 0.006203223; tx = (46.88783 - 601.8873 * tz) / 707.0912 = 0.060985...
  const Eigen::Vector3d t = calib.T_cam_cam0(2).translation();
  EXPECT_NEAR(t.z(), 0.006203223, 1e-12);
  EXPECT_NEAR(t.x(), (46.88783 - 601.8873 * 0.006203223) / 707.0912, 1e-12);
  EXPECT_NEAR(t.y(), (0.1178601 - 183.1104 * 0.006203223) / 707.0912, 1e-12);
  const PinholeCamera cam = calib.camera(2, 1226, 370);
  EXPECT_DOUBLE_EQ(cam.fx, 707.0912);
  EXPECT_DOUBLE_EQ(cam.cx, 601.8873);
  EXPECT_DOUBLE_EQ(cam.cy, 183.1104);
}

TEST(KittiCalibration, BackProjectionInvertsProjection) {
  const TempDir dir;
  const KittiCalibration calib = KittiCalibration::load(calib07(dir));
  const PinholeCamera cam = calib.camera(2, 1226, 370);
  for (const Eigen::Vector3d& p_velo : {Eigen::Vector3d(10, 2, -1), Eigen::Vector3d(20, -3, 0.5),
                                       Eigen::Vector3d(7.5, 0.3, -1.6)}) {
    const auto uv = calib.projectVelodyne(2, p_velo);
    ASSERT_TRUE(uv.has_value());
    const Eigen::Vector3d p_cam2 = calib.T_cam_velo(2) * p_velo;
    // The pixel from P2 * Tr and the pinhole projection of the camera-2 point agree ...
    const auto uv2 = cam.project(p_cam2);
    ASSERT_TRUE(uv2.has_value());
    EXPECT_LT((*uv - *uv2).norm(), 1e-9);
    // ... and back-projecting the pixel with its depth gives the point back.
    EXPECT_LT((cam.backProject(uv->x(), uv->y(), p_cam2.z()) - p_cam2).norm(), 1e-9);
    const Eigen::Vector3d back_velo = calib.T_cam_velo(2).inverse() * cam.backProject(uv->x(), uv->y(), p_cam2.z());
    EXPECT_LT((back_velo - p_velo).norm(), 1e-9);
  }
}

TEST(PinholeCamera, ProjectAndInImage) {
  PinholeCamera c;
  c.fx = 500;
  c.fy = 400;
  c.cx = 320;
  c.cy = 240;
  c.width = 640;
  c.height = 480;
  // (1, -0.5, 2): u = 500 * 1 / 2 + 320 = 570, v = 400 * -0.5 / 2 + 240 = 140.
  const auto uv = c.project({1, -0.5, 2});
  ASSERT_TRUE(uv.has_value());
  EXPECT_DOUBLE_EQ(uv->x(), 570);
  EXPECT_DOUBLE_EQ(uv->y(), 140);
  EXPECT_TRUE(c.inImage(*uv));
  EXPECT_FALSE(c.inImage({640, 10}));
  EXPECT_FALSE(c.inImage({5, 5}, 10.0));
  EXPECT_FALSE(c.project({0, 0, -1}).has_value());
  EXPECT_FALSE(c.project({0, 0, 0}).has_value());
  const Eigen::Matrix3d K = c.K();
  EXPECT_DOUBLE_EQ(K(0, 2), 320);
  EXPECT_DOUBLE_EQ(K(1, 1), 400);
}

const char* kValidCalib =
    "P0: 1 0 0 0 0 1 0 0 0 0 1 0\n"
    "P1: 1 0 0 -0.5 0 1 0 0 0 0 1 0\n"
    "P2: 700 0 600 40 0 700 180 0.1 0 0 1 0.005\n"
    "P3: 700 0 600 -330 0 700 180 2 0 0 1 0.003\n"
    "Tr: 0 -1 0 0 0 0 -1 -0.08 1 0 0 -0.27\n";

TEST(KittiCalibration, SaveLoadRoundTrip) {
  TempDir tmp;
  test::writeFile(tmp.file("calib.txt"), kValidCalib);
  const KittiCalibration a = KittiCalibration::load(tmp.file("calib.txt"));
  EXPECT_DOUBLE_EQ(a.P[2](0, 3), 40);
  EXPECT_DOUBLE_EQ(a.T_cam0_velo.translation().z(), -0.27);
  a.save(tmp.file("out/calib.txt"));
  const KittiCalibration b = KittiCalibration::load(tmp.file("out/calib.txt"));
  for (int i = 0; i < 4; ++i) EXPECT_LT((a.P[i] - b.P[i]).norm(), 1e-9);
  EXPECT_LT((a.T_cam0_velo.matrix() - b.T_cam0_velo.matrix()).norm(), 1e-9);
}

std::string loadError(const std::string& text) {
  TempDir tmp;
  test::writeFile(tmp.file("calib.txt"), text);
  try {
    KittiCalibration::load(tmp.file("calib.txt"));
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    return msg.substr(msg.find("calib.txt"));
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return "";
}

TEST(KittiCalibration, ParseErrorsNameFileAndLine) {
  std::string missing_p2 = kValidCalib;
  missing_p2.erase(missing_p2.find("P2:"), missing_p2.find("P3:") - missing_p2.find("P2:"));
  EXPECT_THAT(loadError(missing_p2), HasSubstr("calib.txt: missing 'P2:' entry"));

  std::string eleven = kValidCalib;
  eleven.replace(eleven.find(" 0.005\n"), 7, "\n");  // P2 loses its last number
  EXPECT_EQ(loadError(eleven), "calib.txt:3: 'P2' expected 12 numbers, found 11");

  std::string text = kValidCalib;
  text.replace(text.find("0 -1 0 0"), 8, "0 -1 x 0");
  EXPECT_EQ(loadError(text), "calib.txt:5: 'Tr' has a non-numeric value");

  std::string nan = kValidCalib;
  nan.replace(nan.find("P0: 1"), 5, "P0: nan");
  EXPECT_EQ(loadError(nan), "calib.txt:1: 'P0' has a non-numeric value");

  EXPECT_EQ(loadError(std::string(kValidCalib) + "garbage line\n"), "calib.txt:6: expected 'KEY: numbers'");

  // A camera matrix whose 3x3 block cannot be inverted, and a Tr that is no rigid motion.
  std::string singular = kValidCalib;
  singular.replace(singular.find("P2: 700 0 600 40 0 700"), 22, "P2: 700 0 600 40 0 0  ");
  EXPECT_EQ(loadError(singular), "calib.txt:3: 'P2' is not a camera matrix (its 3x3 block is singular or fx, fy <= 0)");
  std::string zeros = kValidCalib;
  zeros.replace(zeros.find("Tr: 0 -1 0 0 0 0 -1 -0.08 1 0 0"), 31, "Tr: 0 0 0 0 0 0 0 -0.08 0 0 0");
  EXPECT_THAT(loadError(zeros), HasSubstr("calib.txt:5: 'Tr': the rotation block is not orthonormal"));
  std::string mirror = kValidCalib;
  mirror.replace(mirror.find("Tr: 0 -1 0"), 10, "Tr: 0 1 0 ");
  EXPECT_EQ(loadError(mirror), "calib.txt:5: 'Tr': the rotation block is a reflection (determinant < 0)");
  EXPECT_THROW(KittiCalibration::load("/nonexistent/calib.txt"), Error);
}

}  // namespace
}  // namespace riw
