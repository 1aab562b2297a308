// The synthetic generator writes a Virtual KITTI 2 fixture (synth/vkitti2_export.hpp) that the
// vkitti2 reader reads back: the reader's automatic moving masks (world pose change between
// frames) must equal the generator's own moving masks (CameraFrame::moving_id, the
// moving_masks_2 PNG) pixel for pixel; parked cars never move; bbox.txt's isMoving column,
// poses, intrinsics, frame count and image size agree with the scene. Plus `riwslam synth
// --vkitti2-out`.
#include <riw/core/error.hpp>
#include <riw/datasets/segmentation_dataset.hpp>
#include <riw/datasets/synth/generator.hpp>
#include <riw/datasets/synth/vkitti2_export.hpp>
#include <riw/datasets/vkitti2.hpp>
#include <riw/datasets/weather/synth_weather.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <map>
#include <set>

#include "test_support.hpp"

namespace riw::synth {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::runCli;
using test::TempDir;

constexpr size_t kFrames = 5;
constexpr int kWidth = 320, kHeight = 100;

/// The default urban world (KITTI 00 image size); only the render is reduced.
Scene tinyUrbanScene() {
  ScenarioConfig c;
  c.scenario = Scenario::kUrban;
  c.seed = 3;
  c.frames = kFrames;
  return generateScene(c);
}

/// image_2 at 320 x 100: the full field of view with scaled intrinsics.
SequenceOptions renderOptions() {
  SequenceOptions o;
  o.progress = false;
  o.write_lidar = false;
  o.camera.noise_seed = 3;
  o.camera.width = kWidth;
  o.camera.height = kHeight;
  return o;
}

/// One scene exported once (clone + fog) and the generator's own renders of every frame.
struct Fixture {
  TempDir dir;
  Scene scene = tinyUrbanScene();
  std::vector<CameraFrame> renders;
  std::string clone, fog;

  Fixture() {
    Vkitti2ExportOptions vk;
    vk.out_dir = dir.path();
    vk.scene_name = "Scene07";
    vk.render = renderOptions();
    vk.render.weather = {"fog"};
    EXPECT_EQ(writeVkitti2Scene(scene, vk, weather::makeWeatherHooks({}, vk.render.camera)), kFrames);
    clone = dir.file("Scene07/clone");
    fog = dir.file("Scene07/fog");
    SceneRenderer renderer(scene);
    for (size_t i = 0; i < kFrames; ++i) renders.push_back(renderFrame(renderer, i, renderOptions()).camera);
  }

  /// Scene object (index) of every track, from the pixels: instance id (generator) <-> track
  /// + 1 (reader). Fails the test when the correspondence is not one to one.
  std::map<int, size_t> objectOfTrack(const vkitti2::Scene& vk) const {
    std::map<uint16_t, size_t> object_of_instance;
    for (size_t k = 0; k < scene.objects.size(); ++k)
      if (scene.objects[k].instance_id) object_of_instance[scene.objects[k].instance_id] = k;
    std::map<int, uint16_t> instance_of_track;
    std::map<uint16_t, int> track_of_instance;
    for (size_t i = 0; i < kFrames; ++i) {
      const cv::Mat ids = vk.loadInstanceIds(i);
      const cv::Mat& inst = renders[i].instance;
      for (int y = 0; y < ids.rows; ++y)
        for (int x = 0; x < ids.cols; ++x) {
          const uint16_t id = ids.at<uint16_t>(y, x), in = inst.at<uint16_t>(y, x);
          EXPECT_EQ(id == 0, in == 0) << "frame " << i << " pixel " << x << "," << y;
          if (!id || !in) continue;
          const auto [a, fresh_a] = instance_of_track.emplace(id - 1, in);
          const auto [b, fresh_b] = track_of_instance.emplace(in, id - 1);
          EXPECT_EQ(a->second, in);
          EXPECT_EQ(b->second, id - 1);
        }
    }
    std::map<int, size_t> out;
    for (const auto& [track, instance] : instance_of_track) out[track] = object_of_instance.at(instance);
    return out;
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

TEST(Vkitti2SynthFixture, LayoutFrameCountAndImageSize) {
  const Fixture& f = fixture();
  for (const std::string& var : {f.clone, f.fog}) {
    for (const char* txt : {"bbox.txt", "pose.txt", "info.txt", "intrinsic.txt", "extrinsic.txt"})
      EXPECT_TRUE(fs::is_regular_file(var + "/" + txt)) << var << "/" << txt;
    const vkitti2::Scene vk = vkitti2::Scene::open(var);
    ASSERT_EQ(vk.size(), kFrames);
    EXPECT_TRUE(fs::is_regular_file(var + "/frames/rgb/Camera_0/rgb_00004.jpg"));
    EXPECT_TRUE(fs::is_regular_file(var + "/frames/instanceSegmentation/Camera_0/instancegt_00004.png"));
    EXPECT_FALSE(fs::exists(var + "/frames/rgb/Camera_0/rgb_00005.jpg"));
    for (size_t i = 0; i < kFrames; ++i) {
      EXPECT_EQ(vk.loadRgb(i).size(), cv::Size(kWidth, kHeight));
      EXPECT_EQ(vk.loadInstanceIds(i).size(), cv::Size(kWidth, kHeight));
    }
  }
}

TEST(Vkitti2SynthFixture, ReaderMovingMasksEqualGeneratorMovingMasks) {
  const Fixture& f = fixture();
  const vkitti2::Scene vk = vkitti2::Scene::open(f.clone);
  const std::map<int, size_t> objects = f.objectOfTrack(vk);
  long moving_pixels = 0, parked_pixels = 0;
  for (size_t i = 0; i < kFrames; ++i) {
    const cv::Mat ids = vk.loadInstanceIds(i);
    // The generator's mask in track ids: moving_masks_2 is the instance id where the hit is a
    // moving car; relabel it with the reader's ids at the same pixels.
    cv::Mat expected = cv::Mat::zeros(ids.size(), CV_16UC1);
    ids.copyTo(expected, f.renders[i].moving_id != 0);
    const InstanceMasks masks = vk.loadMovingMasks(i);
    ASSERT_EQ(masks.ids.size(), expected.size());
    EXPECT_EQ(cv::countNonZero(masks.ids != expected), 0) << "frame " << i;
    moving_pixels += cv::countNonZero(expected);
    parked_pixels += cv::countNonZero(ids) - cv::countNonZero(expected);
  }
  // Not vacuous: both kinds of car are in view.
  EXPECT_GT(moving_pixels, 200);
  EXPECT_GT(parked_pixels, 200);
}

TEST(Vkitti2SynthFixture, ParkedCarsNeverMoveAndIsMovingColumnAgrees) {
  const Fixture& f = fixture();
  const vkitti2::Scene vk = vkitti2::Scene::open(f.clone);
  const std::map<int, size_t> objects = f.objectOfTrack(vk);
  std::set<int> parked, moving;
  size_t rows = 0;
  for (size_t i = 0; i < kFrames; ++i) {
    for (const auto& [track, box] : vk.boxes(i)) {
      ASSERT_TRUE(objects.count(track)) << "track " << track << " has a box but no pixels";
      const SceneObject& o = f.scene.objects[objects.at(track)];
      (o.moving ? moving : parked).insert(track);
      EXPECT_EQ(box.is_moving, o.moving) << "frame " << i << " track " << track << " (" << o.role << ")";
      EXPECT_EQ(vk.isMoving(i, track), o.moving) << "frame " << i << " track " << track << " (" << o.role << ")";
      EXPECT_EQ(o.semantic_class, o.moving ? cls::kMovingCar : cls::kCar);
      ++rows;
    }
    // Every car with pixels has a box and a pose row.
    for (const auto& [track, index] : objects) {
      const bool has_pixels = cv::countNonZero(vk.loadInstanceIds(i) == track + 1) > 0;
      EXPECT_EQ(vk.boxes(i).count(track) > 0, has_pixels);
      EXPECT_EQ(vk.objects(i).count(track) > 0, has_pixels);
    }
  }
  EXPECT_GE(parked.size(), 2u);
  EXPECT_GE(moving.size(), 1u);
  EXPECT_GT(rows, kFrames);
}

TEST(Vkitti2SynthFixture, PosesAndCameraMatchTheScene) {
  const Fixture& f = fixture();
  const vkitti2::Scene vk = vkitti2::Scene::open(f.clone);
  const std::map<int, size_t> objects = f.objectOfTrack(vk);
  const PinholeCamera K = renderIntrinsics(f.scene, renderOptions().camera);
  size_t checked = 0;
  for (size_t i = 0; i < kFrames; ++i) {
    const PinholeCamera k = vk.intrinsics(i);
    EXPECT_NEAR(k.fx, K.fx, 1e-6);
    EXPECT_NEAR(k.cx, K.cx, 1e-6);
    EXPECT_NEAR(k.cy, K.cy, 1e-6);
    EXPECT_NEAR(k.fx, 718.856 * kWidth / 1241.0, 1e-6);  // KITTI 00 P2 scaled to 320 px
    const SE3 T_wc = f.scene.cameraPose(i, 2);
    EXPECT_LT((vk.T_world_cam(i).translation() - T_wc.translation()).norm(), 1e-6);
    EXPECT_LT((vk.T_world_cam(i).rotation() - T_wc.rotation()).norm(), 1e-6);
    const double t = f.scene.frameTime(i);
    for (const auto& [track, pose] : vk.objects(i)) {
      const SceneObject& o = f.scene.objects[objects.at(track)];
      const SE3 expected = o.poseAt(t) * kittiObjectFrame();
      EXPECT_LT((pose.worldPose().translation() - expected.translation()).norm(), 1e-5);
      EXPECT_LT((pose.worldPose().rotation() - expected.rotation()).norm(), 1e-5);
      // KITTI object frame: y points down (cars stand upright on the road).
      EXPECT_GT(-pose.worldPose().rotation().col(1).z(), 0.95);
      // The box centre (half a height above the origin, y down) projects into its 2D box,
      // widened by a quarter of the box for occlusion, unless the car is cut by the image border.
      const vkitti2::BBox& b = vk.boxes(i).at(track);
      const auto uv = k.project(pose.camera_position - Eigen::Vector3d(0, pose.height / 2, 0));
      if (!uv || !k.inImage(*uv)) {
        EXPECT_GT(b.truncation_ratio, 0.0) << "frame " << i << " track " << track;
      }
      EXPECT_GE(b.truncation_ratio, 0.0);
      EXPECT_LE(b.truncation_ratio, 1.0);
      if (b.number_pixels < 300 || !uv || b.truncation_ratio > 0) continue;
      const double mx = 0.25 * (b.right - b.left), my = 0.25 * (b.bottom - b.top);
      EXPECT_GE(uv->x(), b.left - mx) << "frame " << i << " track " << track;
      EXPECT_LE(uv->x(), b.right + mx) << "frame " << i << " track " << track;
      EXPECT_GE(uv->y(), b.top - my) << "frame " << i << " track " << track;
      EXPECT_LE(uv->y(), b.bottom + my) << "frame " << i << " track " << track;
      ++checked;
    }
  }
  EXPECT_GT(checked, 0u);
}

TEST(Vkitti2SynthFixture, FogVariationSharesGroundTruthButNotRgb) {
  const Fixture& f = fixture();
  const vkitti2::Scene clone = vkitti2::Scene::open(f.clone), fog = vkitti2::Scene::open(f.fog);
  for (const char* txt : {"bbox.txt", "pose.txt", "info.txt", "intrinsic.txt", "extrinsic.txt"})
    EXPECT_EQ(test::readFile(f.clone + "/" + txt), test::readFile(f.fog + "/" + txt)) << txt;
  for (size_t i = 0; i < kFrames; ++i) {
    EXPECT_EQ(cv::countNonZero(clone.loadInstanceIds(i) != fog.loadInstanceIds(i)), 0);
    EXPECT_EQ(clone.movingTracks(i), fog.movingTracks(i));
    cv::Mat diff;
    cv::absdiff(clone.loadRgb(i), fog.loadRgb(i), diff);
    EXPECT_GT(cv::mean(diff)[0] + cv::mean(diff)[1] + cv::mean(diff)[2], 3.0) << "fog looks like clear, frame " << i;
  }
}

TEST(Vkitti2SynthExport, TruncationOfAProjectedBox) {
  Mesh m;  // a 2 x 2 x 2 m cube centred on its origin
  m.half_extent = {1, 1, 1};
  PinholeCamera cam;
  cam.fx = cam.fy = 100;
  cam.cx = 49.5;
  cam.cy = 49.5;
  cam.width = cam.height = 100;
  // 10 m ahead, centred: corners project to 50 +- 100/9 and 50 +- 100/11 -> fully inside.
  EXPECT_DOUBLE_EQ(truncationRatio(m, SE3(Eigen::Matrix3d::Identity(), {0, 0, 10}), cam), 0.0);
  // 5 m to the left: u spans 49.5 - 600/9 (near face, x = -6) .. 49.5 - 400/11 (far face,
  // x = -4); the part right of the border u = -0.5 is (150/11) / (3000/99) = 0.45 of it.
  EXPECT_NEAR(truncationRatio(m, SE3(Eigen::Matrix3d::Identity(), {-5, 0, 10}), cam), 0.55, 1e-9);
  EXPECT_DOUBLE_EQ(truncationRatio(m, SE3(Eigen::Matrix3d::Identity(), {0, 0, -10}), cam), 1.0);
  EXPECT_GE(truncationRatio(m, SE3(Eigen::Matrix3d::Identity(), {0, 0, 0.5}), cam), 0.5);
}

TEST(Vkitti2SynthExport, NamesAndObjectFrame) {
  EXPECT_EQ(vkitti2VariationName("clear"), "clone");
  for (const char* w : {"fog", "rain", "sunset", "morning", "overcast"}) EXPECT_EQ(vkitti2VariationName(w), w);
  EXPECT_THROW(vkitti2VariationName("snow"), Error);
  EXPECT_EQ(vkitti2SceneName("7"), "Scene07");
  EXPECT_EQ(vkitti2SceneName("00"), "Scene00");
  EXPECT_EQ(vkitti2SceneName("18"), "Scene18");
  EXPECT_EQ(vkitti2SceneName("x1"), "Scenex1");
  // KITTI object axes: x forward, y down, z left, right-handed.
  const Eigen::Matrix3d R = kittiObjectFrame().rotation();
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_LT((R * Eigen::Vector3d::UnitY() - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
  EXPECT_LT((R * Eigen::Vector3d::UnitZ() - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
}

TEST(Vkitti2SynthExport, TrackIdsInOrderOfAppearanceAndAt255CarsAnError) {
  Scene s;
  for (uint16_t id = 1; id <= 300; ++id) {
    SceneObject o;
    o.instance_id = id;
    o.semantic_class = cls::kCar;
    s.objects.push_back(o);
  }
  s.objects.insert(s.objects.begin(), SceneObject{});  // stuff (instance 0) first, as generated
  Vkitti2TrackMap tracks(s);
  cv::Mat inst = cv::Mat::zeros(2, 3, CV_16UC1);
  inst.at<uint16_t>(0, 0) = 9;
  inst.at<uint16_t>(1, 2) = 4;
  tracks.observe(inst);
  EXPECT_EQ(tracks.track(4), 0);  // instance 4 (object index 4) before instance 9
  EXPECT_EQ(tracks.track(9), 1);
  EXPECT_EQ(tracks.track(0), -1);
  EXPECT_EQ(tracks.track(5), -1);
  const cv::Mat ids = tracks.instanceIds(inst);
  EXPECT_EQ(ids.at<uint16_t>(1, 2), 1);
  EXPECT_EQ(ids.at<uint16_t>(0, 0), 2);
  EXPECT_EQ(cv::countNonZero(ids), 2);
  cv::Mat many(1, 300, CV_16UC1);
  for (int x = 0; x < 300; ++x) many.at<uint16_t>(0, x) = static_cast<uint16_t>(x + 1);
  try {
    tracks.observe(many);
    FAIL() << "no error for 300 cars";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("more than 255 cars"));
  }
}

TEST(Vkitti2SynthCli, WritesTheVkitti2Layout) {
  TempDir dir;
  // Full image size (a smaller scene image is a crop that shows no car), sparse LiDAR.
  test::writeFile(dir.file("small.yaml"), "lidar:\n  azimuth_steps: 400\n");
  const auto r = runCli("synth --out " + dir.file("kitti") + " --vkitti2-out " + dir.file("vk") +
                        " --sequence 7 --frames 2 --seed 2 --quiet --weather fog --config " + dir.file("small.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("Virtual KITTI 2 layout"));
  for (const char* var : {"clone", "fog"}) {
    const std::string v = dir.file(std::string("vk/Scene07/") + var);
    const vkitti2::Scene vk = vkitti2::Scene::open(v);
    ASSERT_EQ(vk.size(), 2u) << v;
    EXPECT_EQ(vk.loadRgb(1).size(), cv::Size(1241, 376));
    // The reader's moving masks are the KITTI tree's moving_masks_2.
    for (size_t i = 0; i < 2; ++i) {
      const cv::Mat mm = cv::imread(dir.file("kitti/sequences/7/moving_masks_2/00000" + std::to_string(i) + ".png"),
                                    cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(mm.empty());
      EXPECT_GT(cv::countNonZero(mm), 100) << "no moving car in view";
      EXPECT_EQ(cv::countNonZero((mm != 0) != (vk.loadMovingMasks(i).ids != 0)), 0) << var << " frame " << i;
    }
  }
  // clone's rgb is image_2's render: its JPEG (quality 95) has the very bytes of image_2's
  // pixels encoded the same way.
  const cv::Mat png = cv::imread(dir.file("kitti/sequences/7/image_2/000001.png"));
  std::vector<uchar> jpg;
  ASSERT_TRUE(cv::imencode(".jpg", png, jpg, {cv::IMWRITE_JPEG_QUALITY, 95}));
  EXPECT_TRUE(std::string(jpg.begin(), jpg.end()) ==
              test::readFile(dir.file("vk/Scene07/clone/frames/rgb/Camera_0/rgb_00001.jpg")));
}

// The training index reads the same tree: every variation's frames as pairs, with the reader's
// moving masks (equal to the generator's, as checked above), clone counted as clear weather.
TEST(Vkitti2SynthFixture, SegmentationDatasetListsPairsWithMovingMasks) {
  const Fixture& f = fixture();
  SegmentationDatasetOptions o;
  o.split = "all";
  const SegmentationDataset all = SegmentationDataset::open(f.dir.path(), o);
  ASSERT_EQ(all.size(), 2 * kFrames);
  o.subset = "fog";
  const SegmentationDataset fog = SegmentationDataset::open(f.dir.path(), o);
  ASSERT_EQ(fog.size(), kFrames);
  o.subset = "clear";
  const SegmentationDataset clear = SegmentationDataset::open(f.dir.path(), o);
  ASSERT_EQ(clear.size(), kFrames);
  for (size_t i = 0; i < kFrames; ++i) {
    EXPECT_EQ(fog.sample(i).variant, "fog");
    const SegmentationPair p = clear.load(i);
    EXPECT_EQ(cv::countNonZero((p.mask_t != 0) != (f.renders[i].moving_id != 0)), 0) << "frame " << i;
  }
  EXPECT_THAT(clear.sample(kFrames - 1).image_t1, HasSubstr("rgb_00003.jpg"));
}

TEST(Vkitti2SynthCli, UnwritableDirectoryIsAnError) {
  TempDir dir;
  test::writeFile(dir.file("file"), "x");
  test::writeFile(dir.file("small.yaml"), "scene:\n  image_width: 160\n  image_height: 50\nlidar:\n  azimuth_steps: 100\n");
  const auto r = runCli("synth --out " + dir.file("kitti") + " --vkitti2-out " + dir.file("file/vk") +
                        " --frames 1 --quiet --config " + dir.file("small.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("error:"));
  EXPECT_FALSE(fs::exists(dir.file("kitti/sequences"))) << "the bad directory is found before the long run";
}

}  // namespace
}  // namespace riw::synth
