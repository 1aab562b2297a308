// Virtual KITTI 2: a fixture written with vkitti2::Writer in the release layout and read back with
// vkitti2::Scene; moving masks are checked against the constructed object motion.
#include <riw/core/error.hpp>
#include <riw/datasets/vkitti2.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include "test_support.hpp"

namespace riw::vkitti2 {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::TempDir;

constexpr int kFrames = 6, kWidth = 64, kHeight = 48;

SE3 yawAt(double yaw, const Eigen::Vector3d& t) { return SE3(rotationFromEuler(yaw, 0, 0), t); }

/// The constructed scene: where each track is at frame t, whether it is visible, and whether it
/// truly moves from t to t+1 (from t-1 to t at its last frame).
struct Track {
  int id;
  cv::Rect rect;  // its pixels in the id image
  std::function<SE3(int)> pose;
  std::function<bool(int)> visible;
  std::function<bool(int)> moving;
};

std::vector<Track> constructedTracks() {
  auto always = [](int) { return true; };
  auto never = [](int) { return false; };
  return {
      {0, {2, 2, 8, 6}, [](int) { return yawAt(0.3, {5, 0, 10}); }, always, never},                     // parked
      {1, {12, 2, 8, 6}, [](int t) { return yawAt(0.0, {0.5 * t, 0, 15}); }, always, always},           // driving
      {2, {22, 2, 8, 6}, [](int t) { return yawAt(0.0, {0.5 * std::min(t, 3), 0, 20}); }, always,
       [](int t) { return t < 3; }},                                                                     // stops at 3
      {3, {32, 2, 8, 6}, [](int t) { return yawAt(0.05 * t, {-4, 0, 12}); }, always, always},          // turning
      {4, {42, 2, 8, 6}, [](int) { return yawAt(0.0, {3, 0, 30}); }, [](int t) { return t == 2; },
       [](int t) { return t == 2; }},                                                                    // seen once
      {5, {0, 0, 0, 0}, [](int t) { return yawAt(0.0, {1.0 * t, 0, 40}); }, never, always},            // never seen
      {6, {2, 20, 8, 6}, [](int t) { return yawAt(0.0, {0.01 * t, 0, 25}); }, always, never},          // < threshold
  };
}

SE3 cameraInWorld(int t) { return SE3(rotationFromEuler(0.02 * t, 0.01, 0), Eigen::Vector3d(0.8 * t, -1.6, 0.3 * t)); }

/// Writes the fixture; with explicit_flags the writer gets the constructed isMoving, otherwise it
/// derives the column from the poses.
void writeFixture(const std::string& dir, bool explicit_flags) {
  Writer w(dir);
  const auto tracks = constructedTracks();
  for (int t = 0; t < kFrames; ++t) {
    WriterFrame f;
    f.rgb = cv::Mat(kHeight, kWidth, CV_8UC3, cv::Scalar(40 + 10 * t, 90, 160));
    f.instance_ids = cv::Mat::zeros(kHeight, kWidth, CV_16UC1);
    f.T_cam_world = cameraInWorld(t).inverse();
    f.camera.fx = f.camera.fy = 50;
    f.camera.cx = 32;
    f.camera.cy = 24;
    for (const Track& k : tracks) {
      if (!k.visible(t) && k.id != 5) continue;
      WriterObject o;
      o.track = k.id;
      o.T_world_object = k.pose(t);
      if (explicit_flags || k.id == 4) o.is_moving = k.moving(t);
      if (k.visible(t)) f.instance_ids(k.rect).setTo(k.id + 1);
      f.objects.push_back(o);
    }
    w.addFrame(f);
  }
  ObjectInfo van;
  van.track = 3;
  van.label = "Van";
  van.model = "Van";
  van.color = "White";
  w.finish({van});
}

TEST(Vkitti2Euler, RoundTripAndConvention) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> a(-3.1, 3.1), b(-1.5, 1.5);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Matrix3d R = rotationFromEuler(a(rng), b(rng), a(rng));
    const Eigen::Vector3d e = eulerFromRotation(R);
    EXPECT_LT((rotationFromEuler(e[0], e[1], e[2]) - R).norm(), 1e-9);
  }
  // R = Ry * Rx * Rz: a pure ry turns the camera z axis towards +x.
  const Eigen::Matrix3d Ry = rotationFromEuler(M_PI / 2, 0, 0);
  EXPECT_LT((Ry * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  const Eigen::Matrix3d R = rotationFromEuler(0.3, 0.2, 0.1);
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()) *
                                    Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ())).toRotationMatrix();
  EXPECT_LT((R - expected).norm(), 1e-12);
  // Gimbal lock keeps the rotation.
  const Eigen::Matrix3d G = rotationFromEuler(0.4, M_PI / 2, 0.1);
  const Eigen::Vector3d g = eulerFromRotation(G);
  EXPECT_LT((rotationFromEuler(g[0], g[1], g[2]) - G).norm(), 1e-9);
}

TEST(Vkitti2Png, InstanceImagesAreIndexedPngsThatRoundTrip) {
  TempDir tmp;
  cv::Mat ids(30, 41, CV_16UC1);
  for (int y = 0; y < ids.rows; ++y)
    for (int x = 0; x < ids.cols; ++x) ids.at<uint16_t>(y, x) = static_cast<uint16_t>((x + 7 * y) % 200);
  writeInstancePng(tmp.file("instancegt_00000.png"), ids);
  EXPECT_EQ(cv::countNonZero(readInstancePng(tmp.file("instancegt_00000.png")) != ids), 0);
  // The file is an 8-bit palette PNG, as in the release: IHDR bit depth (byte 24) 8, colour type (byte 25) 3.
  const std::string bytes = test::readFile(tmp.file("instancegt_00000.png"));
  ASSERT_GT(bytes.size(), 26u);
  EXPECT_EQ(bytes[24], 8);
  EXPECT_EQ(bytes[25], 3);
  // OpenCV would expand the palette into colours, which is why the reader uses libpng.
  EXPECT_EQ(cv::imread(tmp.file("instancegt_00000.png"), cv::IMREAD_UNCHANGED).channels(), 3);

  // Grey 8- and 16-bit PNGs read as their values; colour PNGs and garbage are errors.
  cv::Mat grey8;
  ids.convertTo(grey8, CV_8U);
  cv::imwrite(tmp.file("g8.png"), grey8);
  EXPECT_EQ(cv::countNonZero(readInstancePng(tmp.file("g8.png")) != ids), 0);
  cv::Mat big = ids * 300;
  cv::imwrite(tmp.file("g16.png"), big);
  EXPECT_EQ(cv::countNonZero(readInstancePng(tmp.file("g16.png")) != big), 0);
  cv::imwrite(tmp.file("rgb.png"), cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3)));
  EXPECT_THAT([&] { readInstancePng(tmp.file("rgb.png")); },
              ::testing::ThrowsMessage<Error>(HasSubstr("rgb.png: instance image must be an indexed or grey PNG")));
  test::writeFile(tmp.file("bad.png"), "not a png at all");
  EXPECT_THAT([&] { readInstancePng(tmp.file("bad.png")); }, ::testing::ThrowsMessage<Error>(HasSubstr("bad.png: not a PNG")));
  test::writeFile(tmp.file("cut.png"), bytes.substr(0, bytes.size() / 2));
  EXPECT_THAT([&] { readInstancePng(tmp.file("cut.png")); }, ::testing::ThrowsMessage<Error>(HasSubstr("cut.png: ")));
  EXPECT_THROW(writeInstancePng(tmp.file("too_big.png"), cv::Mat(2, 2, CV_16UC1, cv::Scalar(256))), Error);
}

class Vkitti2Fixture : public ::testing::TestWithParam<bool> {};

TEST_P(Vkitti2Fixture, MovingMasksFollowTheConstructedMotion) {
  TempDir tmp;
  const std::string dir = tmp.file("Scene01/fog");
  writeFixture(dir, /*explicit_flags=*/GetParam());
  for (const char* f : {"bbox.txt", "pose.txt", "info.txt", "intrinsic.txt", "extrinsic.txt", "colors.txt",
                        "frames/rgb/Camera_0/rgb_00005.jpg", "frames/instanceSegmentation/Camera_0/instancegt_00005.png"})
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;

  const Scene scene = Scene::open(dir);
  ASSERT_EQ(scene.size(), static_cast<size_t>(kFrames));
  EXPECT_EQ(scene.info().at(3).label, "Van");
  EXPECT_EQ(scene.info().at(1).label, "Car");
  EXPECT_EQ(scene.info().count(5), 0u);  // never visible: no rows at all
  const auto tracks = constructedTracks();
  for (int t = 0; t < kFrames; ++t) {
    EXPECT_LT((scene.T_world_cam(t).matrix() - cameraInWorld(t).matrix()).norm(), 1e-8);
    const PinholeCamera cam = scene.intrinsics(t);
    EXPECT_DOUBLE_EQ(cam.fx, 50);
    EXPECT_DOUBLE_EQ(cam.cy, 24);
    EXPECT_EQ(cam.width, kWidth);
    EXPECT_EQ(scene.loadRgb(t).size(), cv::Size(kWidth, kHeight));

    cv::Mat expected_ids = cv::Mat::zeros(kHeight, kWidth, CV_16UC1);
    cv::Mat expected_moving = cv::Mat::zeros(kHeight, kWidth, CV_16UC1);
    std::vector<int> expected_tracks;
    for (const Track& k : tracks) {
      if (!k.visible(t)) {
        EXPECT_EQ(scene.objects(t).count(k.id), 0u);
        continue;
      }
      expected_ids(k.rect).setTo(k.id + 1);
      ASSERT_EQ(scene.objects(t).count(k.id), 1u) << "frame " << t << " track " << k.id;
      const ObjectPose& p = scene.objects(t).at(k.id);
      EXPECT_LT((p.worldPose().matrix() - k.pose(t).matrix()).norm(), 1e-7);
      EXPECT_LT((p.cameraPose().matrix() - (cameraInWorld(t).inverse() * k.pose(t)).matrix()).norm(), 1e-7);
      const BBox& b = scene.boxes(t).at(k.id);
      EXPECT_EQ(b.left, k.rect.x);
      EXPECT_EQ(b.right, k.rect.x + k.rect.width - 1);
      EXPECT_EQ(b.top, k.rect.y);
      EXPECT_EQ(b.bottom, k.rect.y + k.rect.height - 1);
      EXPECT_EQ(b.number_pixels, k.rect.area());
      EXPECT_DOUBLE_EQ(b.occupancy_ratio, 1.0);
      // The automatic decision, the isMoving column and the construction agree.
      EXPECT_EQ(scene.isMoving(t, k.id), k.moving(t)) << "frame " << t << " track " << k.id;
      EXPECT_EQ(scene.isMovingFlag(t, k.id), std::optional<bool>(k.moving(t))) << "frame " << t << " track " << k.id;
      if (k.moving(t)) {
        expected_moving(k.rect).setTo(k.id + 1);
        expected_tracks.push_back(k.id);
      }
    }
    EXPECT_EQ(scene.movingTracks(t), expected_tracks) << "frame " << t;
    EXPECT_EQ(cv::countNonZero(scene.loadInstanceIds(t) != expected_ids), 0) << "frame " << t;
    const InstanceMasks masks = scene.loadMovingMasks(t);
    ASSERT_EQ(masks.ids.type(), CV_16UC1);
    EXPECT_EQ(cv::countNonZero(masks.ids != expected_moving), 0) << "frame " << t;
    EXPECT_EQ(masks.scores.size(), expected_tracks.size());
    for (int id : expected_tracks) EXPECT_FLOAT_EQ(masks.scores.at(static_cast<uint16_t>(id + 1)), 1.0f);
  }
  // Track 2 stops at frame 3: masks 0..2 hold it, 3..5 do not.
  EXPECT_EQ(cv::countNonZero(scene.loadMovingMasks(2).ids == 3), 48);
  EXPECT_EQ(cv::countNonZero(scene.loadMovingMasks(3).ids == 3), 0);
}

INSTANTIATE_TEST_SUITE_P(Flags, Vkitti2Fixture, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "GivenIsMoving" : "DerivedIsMoving"; });

TEST(Vkitti2Scene, ThresholdsAreConfigurable) {
  TempDir tmp;
  writeFixture(tmp.file("Scene02/clone"), false);
  SceneOptions strict;
  strict.motion.min_translation_m = 0.005;  // track 6 drifts 1 cm per frame: now moving
  const Scene s = Scene::open(tmp.file("Scene02/clone"), strict);
  EXPECT_TRUE(s.isMoving(0, 6));
  EXPECT_EQ(s.isMovingFlag(0, 6), std::optional<bool>(false));  // the file still says what was written
  EXPECT_FALSE(s.isMoving(0, 0));
  EXPECT_FALSE(s.isMoving(0, 42));  // unknown track
  EXPECT_FALSE(s.isMoving(99, 1));  // beyond the sequence
  SE3 a, b(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.02, 0, 0));
  EXPECT_FALSE(poseChanged(a, b, MotionConfig{}));
  EXPECT_TRUE(poseChanged(a, b, MotionConfig{0.01, 0.01}));
  EXPECT_TRUE(poseChanged(a, SE3(rotationFromEuler(0.02, 0, 0), Eigen::Vector3d::Zero()), MotionConfig{}));
}

TEST(Vkitti2Scene, SplitReleaseLayoutIsFound) {
  TempDir tmp;
  const std::string rgb = tmp.file("vkitti_2.0.3_rgb/Scene06/rain");
  writeFixture(rgb, false);
  const std::string textgt = tmp.file("vkitti_2.0.3_textgt/Scene06/rain");
  const std::string inst = tmp.file("vkitti_2.0.3_instanceSegmentation/Scene06/rain/frames");
  fs::create_directories(textgt);
  fs::create_directories(inst);
  for (const char* f : {"bbox.txt", "pose.txt", "info.txt", "intrinsic.txt", "extrinsic.txt", "colors.txt"})
    fs::rename(rgb + "/" + f, textgt + "/" + f);
  fs::rename(rgb + "/frames/instanceSegmentation", inst + "/instanceSegmentation");
  const Scene s = Scene::open(rgb);
  EXPECT_EQ(s.layout().textgt_dir, textgt);
  EXPECT_EQ(s.layout().instance_dir, inst + "/instanceSegmentation/Camera_0");
  EXPECT_EQ(s.size(), static_cast<size_t>(kFrames));
  EXPECT_EQ(s.movingTracks(4), (std::vector<int>{1, 3}));
  EXPECT_EQ(cv::countNonZero(s.loadMovingMasks(4).ids), 2 * 48);
}

// ---- bad input: one-line errors naming file:line ----

std::vector<std::string> readLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}
void writeLines(const std::string& path, const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  test::writeFile(path, text);
}

std::string openError(const std::string& dir) {
  try {
    Scene::open(dir);
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos);
    return msg.substr(msg.find_last_of('/') + 1);
  }
  return "<no error>";
}

TEST(Vkitti2Errors, TextFilesNameFileAndLine) {
  TempDir tmp;
  const std::string dir = tmp.file("Scene18/morning");
  writeFixture(dir, false);
  const auto pristine = [&](const char* f) { return readLines(dir + "/" + f); };
  const auto pose = pristine("pose.txt"), bbox = pristine("bbox.txt"), ext = pristine("extrinsic.txt"),
             intr = pristine("intrinsic.txt");

  auto p = pose;
  p[2] = p[2].substr(0, p[2].find_last_of(' '));
  writeLines(dir + "/pose.txt", p);
  EXPECT_EQ(openError(dir), "pose.txt:3: expected 19 columns, found 18");
  p = pose;
  p[4] = "9" + p[4].substr(p[4].find(' '));
  writeLines(dir + "/pose.txt", p);
  EXPECT_EQ(openError(dir), "pose.txt:5: frame 9 beyond the 6 frames of extrinsic.txt");
  p = pose;
  p.push_back(pose[1]);
  writeLines(dir + "/pose.txt", p);
  EXPECT_THAT(openError(dir), HasSubstr("pose.txt:" + std::to_string(p.size()) + ": track 0 listed twice in frame 0"));
  writeLines(dir + "/pose.txt", pose);

  auto b = bbox;
  b[1] = b[1].substr(0, b[1].find_last_of(' ')) + " maybe";
  writeLines(dir + "/bbox.txt", b);
  EXPECT_EQ(openError(dir), "bbox.txt:2: column 11: expected True or False, found 'maybe'");
  b = bbox;
  b[0] = "frame cameraID trackID left right top bottom";
  writeLines(dir + "/bbox.txt", b);
  EXPECT_THAT(openError(dir), HasSubstr("bbox.txt:1: expected the header 'frame cameraID trackID left right"));
  writeLines(dir + "/bbox.txt", bbox);

  auto e = ext;
  e.erase(e.begin() + 2);  // frame 1 missing
  writeLines(dir + "/extrinsic.txt", e);
  EXPECT_EQ(openError(dir), "extrinsic.txt:3: frame 2 where frame 1 was expected (camera 0)");
  e = ext;
  e[1] = e[1].substr(0, e[1].size() - 1) + "2";  // last matrix row 0 0 0 2
  writeLines(dir + "/extrinsic.txt", e);
  EXPECT_EQ(openError(dir), "extrinsic.txt:2: last matrix row must be 0 0 0 1");
  writeLines(dir + "/extrinsic.txt", ext);

  auto k = intr;
  k[1] = "0 0 nan 50 32 24";
  writeLines(dir + "/intrinsic.txt", k);
  EXPECT_EQ(openError(dir), "intrinsic.txt:2: column 3: not a finite number: 'nan'");
  writeLines(dir + "/intrinsic.txt", intr);

  fs::remove(dir + "/info.txt");
  EXPECT_EQ(openError(dir), "info.txt: cannot open file");
}

TEST(Vkitti2Errors, MissingImagesAreNamed) {
  TempDir tmp;
  const std::string dir = tmp.file("Scene20/overcast");
  writeFixture(dir, false);
  fs::remove(dir + "/frames/instanceSegmentation/Camera_0/instancegt_00002.png");
  const Scene s = Scene::open(dir);  // instance images are read lazily
  EXPECT_THAT([&] { s.loadMovingMasks(2); },
              ::testing::ThrowsMessage<Error>(HasSubstr("instancegt_00002.png: cannot open instance image")));
  fs::remove(dir + "/frames/rgb/Camera_0/rgb_00003.jpg");
  EXPECT_EQ(openError(dir), "rgb_00003.jpg: missing frame 3 of 6");
}

TEST(Vkitti2Errors, WriterRejectsBadFrames) {
  TempDir tmp;
  Writer w(tmp.file("x"));
  WriterFrame f;
  f.rgb = cv::Mat(4, 4, CV_8UC3, cv::Scalar(0));
  f.instance_ids = cv::Mat::zeros(4, 5, CV_16UC1);
  f.camera.fx = f.camera.fy = 10;
  EXPECT_THROW(w.addFrame(f), Error);  // size mismatch
  f.instance_ids = cv::Mat::zeros(4, 4, CV_16UC1);
  WriterObject o;
  o.track = 300;
  f.objects = {o};
  EXPECT_THROW(w.addFrame(f), Error);  // does not fit an 8-bit index
  o.track = 1;
  f.objects = {o, o};
  EXPECT_THROW(w.addFrame(f), Error);  // duplicate track
  f.objects = {o};
  f.camera.fx = 0;
  EXPECT_THROW(w.addFrame(f), Error);
  f.camera.fx = 10;
  f.instance_ids.at<uint16_t>(0, 0) = 256;
  EXPECT_THROW(w.addFrame(f), Error);
  EXPECT_EQ(w.size(), 0u);
  EXPECT_FALSE(fs::exists(tmp.file("x/frames")));  // rejected frames write nothing
}

}  // namespace
}  // namespace riw::vkitti2
