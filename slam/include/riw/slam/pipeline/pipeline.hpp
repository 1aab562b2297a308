#pragma once
// The DV-LOAM-style pipeline (Wang et al., Remote Sensing 2021) with moving-object removal:
//   every frame : direct visual tracking against the current keyframe (LiDAR depth)
//   keyframes   : the segmenter runs on (image_k, image_k+1) in a worker thread; when its masks
//                 arrive the dynamic filter strips masked LiDAR points and clusters, LiDAR
//                 scan-to-map (Ceres) refines the visual pose, the keyframe is re-anchored in the
//                 tracker with masked visual points, and the cleaned scan is fused into the
//                 OctoMap (worker). Tracking does not wait for the masks (SegmentationPolicy).
//   other frames: T_world_j = T_world_kf (refined) * T_kf_j (visual).
// Mode `lidar` runs LiDAR odometry on every frame instead (segmenter `oracle` then flags
// labelled moving points). World = velodyne frame of the first frame; posesCam0() converts to
// KITTI's camera-0 convention.
#include <riw/core/camera.hpp>
#include <riw/core/config.hpp>
#include <riw/core/point_cloud.hpp>
#include <riw/core/timing.hpp>
#include <riw/segmentation/motion_segmenter.hpp>
#include <riw/slam/dynamic/dynamic_filter.hpp>
#include <riw/slam/lidar/lidar_odometry.hpp>
#include <riw/slam/map/map_fusion.hpp>
#include <riw/slam/visual/direct_tracker.hpp>
#include <riw/slam/visual/keyframe_selector.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace riw::slam {

enum class PipelineMode { kVisualLidar, kLidar };
/// "visual-lidar" | "lidar"; throws riw::Error otherwise.
PipelineMode parsePipelineMode(const std::string& name);
std::string pipelineModeName(PipelineMode mode);

/// What tracking does while a keyframe waits for its masks. A keyframe's dynamic filter, LiDAR
/// refinement and map fusion run once its masks are there (keyframes in order).
enum class SegmentationPolicy {
  /// One keyframe waits at a time (no keyframe is selected meanwhile); frames are tracked against
  /// the last masked keyframe, and tracking waits for the masks once max_segmentation_lag frames
  /// passed or that reference grew poor (a frame saw less than keyframes.min_visible_ratio of
  /// it). The previous release's behaviour; a slow segmenter slows every frame down.
  kWait,
  /// As kWait, but tracking waits for masks at most max_mask_wait_ms a frame: a fast segmenter
  /// (the oracle) is waited for, a slow one (RiWNet on 2 cores) never holds the frame rate down,
  /// as LOAM's mapping runs behind its odometry. When the reference grew poor and the masks are
  /// late, the waiting keyframe becomes the reference unmasked (its points are re-selected with
  /// the masks when they arrive: KeyframeReport::tracked_before_masks), and keyframes are selected
  /// behind it as usual. The segmenter always takes the newest keyframe waiting and skips older
  /// ones still queued (AsyncSegmenter latest_only; LOAM's mapping drops stale frames so:
  /// KeyframeReport::segmentation_skipped), and a keyframe whose masks are not there
  /// max_mask_lag frames after it is refined without them (KeyframeReport::masks_late): the
  /// LiDAR refinement keeps the trajectory right and must not wait for a slow network (synthetic
  /// jam, RiWNet: 60 frames without refinement made t_err 18 %). Keyframes without masks are
  /// LiDAR-refined like `none` ones but only add their range images to the map, not their scans.
  /// So the segmenter's speed sets which keyframes get masks, never the frame rate: all of them
  /// when it keeps up, about one per segmentation time when it does not. Two waits are bounded by
  /// one segmentation instead of max_mask_wait_ms: the first keyframe's masks (it seeds the map),
  /// and those of a keyframe tracking failed on (in stop-and-go traffic an unmasked or late
  /// reference there made t_err 0.35-0.76 % instead of 0.07 %: synthetic jam, oracle delayed
  /// 250 ms, 10 Hz playback).
  kAsync,
};
/// "wait" | "async"; throws riw::Error otherwise.
SegmentationPolicy parseSegmentationPolicy(const std::string& name);
std::string segmentationPolicyName(SegmentationPolicy policy);

struct PipelineConfig {
  PipelineMode mode = PipelineMode::kVisualLidar;
  lidar::LidarOdometryConfig lidar;          // section "lidar"
  visual::DirectTrackerConfig visual;        // section "visual"
  /// Section "keyframes". Defaults: max_translation 1.5 m, min_motion_interval 2. Measured with
  /// `run` (synthetic, loaded 2 cores): the static urban route (120 frames, seed 21) drifts less
  /// with more keyframes (2.0 m: 42 keyframes, t_err 0.069 %; 1.5 m: 60, 0.058 %; lidar mode
  /// 0.057 %); at highway speed (2.2 m a frame, 300 frames, seed 7) every frame was a keyframe and
  /// LiDAR mapping ran on each (298 keyframes, t_err 0.249 %), min_motion_interval 2 halves that
  /// (157, 0.270 %).
  visual::KeyframeSelectorConfig keyframes;
  DynamicFilterConfig dynamic;               // section "dynamic"
  /// Section "fusion". The pipeline casts one ray per 1 m cell of endpoints (every leaf is still
  /// a hit): 154 instead of 317 ms a scan on the 400-frame urban run, the same SA/DA on the foggy
  /// jam (the visibility check does most of the carving), and fusion keeps up on 2 cores.
  MapFusionConfig fusion = [] {
    MapFusionConfig f;
    f.ray_voxel = 1.0;
    return f;
  }();
  bool fuse_map = true;            // OctoMap fusion of keyframes
  double fusion_min_distance = 6.0;  // m; a keyframe is fused when this far from the last fused one
                                     // (fusion costs ~150 ms a scan: it must keep up on 2 cores)
  double visibility_min_distance = 2.0;  // m; keyframes between fused ones add a range image for
                                         // the map's visibility check (~4 ms each) this often
  /// Nice levels the fusion worker runs below the tracking thread and the segmenter: fusion only
  /// has to be done by finish(), while tracking sets the frame rate and the segmenter which
  /// keyframes get masks (2 cores: the three compete).
  int fusion_niceness = 10;
  /// Nice levels the segmenter's worker (and its LibTorch threads) runs below tracking, above
  /// fusion. riwnet on the 300-frame highway at 10 Hz (bench_pipeline): late frames 46 / 35 / 25
  /// at 0 / 5 / 10, keyframes masked 139 / 143 / 145 of ~155.
  int segmentation_niceness = 5;
  /// Visual-lidar mode: lidar.plane_voxel of the keyframe registration (0 = lidar.plane_voxel).
  /// LiDAR runs on keyframes only (~40 % of the frames), so it affords denser planes than lidar
  /// mode's 1.0 m: 400-frame static urban t_err 0.066 % -> 0.042 % (lidar mode: 0.050 %).
  double keyframe_plane_voxel = 0.7;
  bool window_refinement = true;   // sliding-window photometric refinement of every frame
  SegmentationPolicy segmentation_policy = SegmentationPolicy::kAsync;
  int max_segmentation_lag = 2;    // kWait: frames a keyframe may wait for its masks before tracking waits
  /// Frames after a keyframe whose scans a segmenter that needs neighbour scans gets (1: frame
  /// t+1; 2: t+1 and t+2, ...). Its request waits until the last of them is in, so its masks
  /// come lookahead - 1 frames later; image segmenters are never held back. lidar-motion at 2:
  /// kitti-mini 01's map DA 87.9 -> 94.9 % (SA 99.85 -> 99.81 %: the first keyframe gets a
  /// second scan to see through), but the foggy jam's t_err 0.389 -> 0.561 % (deterministic
  /// masks; 0.682 % when max_segmentation_lag counts from frame t+1 instead); at 3, 01's SA
  /// falls to 99.20 %. So 1 by default.
  int segmentation_lookahead = 1;
  /// kAsync: the longest tracking waits for masks in one frame. At 10 frames/s a frame has 100 ms
  /// and tracking + LiDAR mapping take 30-60 ms of it (2 cores); the oracle answers within a few
  /// ms, RiWNet in 170-550 ms (1 thread, idle to loaded machine).
  double max_mask_wait_ms = 20.0;
  /// kAsync: frames a keyframe waits for its masks before it is refined without them. 5 frames =
  /// 0.5 s at KITTI's 10 Hz: RiWNet (170-250 ms a pair on 1 thread, plus the frame t+1 it needs)
  /// is in time on an idle machine; a pipeline running faster than real time outruns it.
  int max_mask_lag = 5;
  /// Keyframes take their masks exactly max_segmentation_lag frames after the keyframe (or when
  /// tracking needs them sooner), never as soon as they happen to be ready: the results no longer
  /// depend on the segmenter's speed or the machine's load and repeat run to run (comparisons,
  /// tests). Tracking then waits for slow segmenters (kWait, whatever segmentation_policy says).
  bool deterministic_masks = false;
  /// Oracle only: also flag labelled moving points outside the camera's view (a 360-degree
  /// oracle); off by default so the oracle measures what image masks can do.
  bool oracle_full_scan = false;
  /// A keyframe whose visual estimate is this far from the LiDAR's own constant-velocity
  /// prediction is registered from both; the registration with more inliers wins. Guards against
  /// photometric tracking locked onto cars moving with us (stop-and-go traffic).
  double hypothesis_disagreement_m = 0.15;

  /// Reads keys mode, fuse_map, fusion_min_distance, visibility_min_distance, window_refinement,
  /// segmentation_policy, max_segmentation_lag, segmentation_lookahead, max_mask_wait_ms, max_mask_lag, deterministic_masks,
  /// fusion_niceness, segmentation_niceness, oracle_full_scan, hypothesis_disagreement_m,
  /// keyframe_plane_voxel and
  /// the sections above.
  /// The caller calls finish() on the root reader.
  static PipelineConfig fromConfig(ConfigReader& root);
};

/// One input frame. The image is needed in visual-lidar mode.
struct PipelineFrame {
  size_t index = 0;
  PointCloud scan;         // velodyne frame; labels optional
  cv::Mat image;           // image_2, BGR
  cv::Mat gt_moving_mask;  // CV_16UC1, for the oracle (may be empty)
};

struct KeyframeReport {
  size_t frame = 0;
  size_t instances = 0;            // masked instances
  double segmentation_ms = 0;      // in the worker
  bool segmented = false;          // the segmenter's masks were applied (none, failed or skipped: false)
  int frames_waited = 0;           // frames between the keyframe and its masks
  bool tracked_before_masks = false;  // kAsync: became the tracking reference unmasked, refreshed now
  bool segmentation_skipped = false;  // kAsync: a newer keyframe was waiting, the segmenter skipped it
  bool masks_late = false;            // kAsync: no masks max_mask_lag frames after it
                                      // (both: LiDAR-refined without masks, only its range image fused)
  DynamicFilterCounts dynamic;     // what the filter removed
  size_t labelled_dynamic = 0;     // labelled moving points in the scan (oracle_full_scan / lidar mode)
  lidar::LidarFrameResult lidar;   // scan-to-map refinement
  bool visual_guess_rejected = false;  // the LiDAR's own prediction registered better
  std::string warning;
};

struct PipelineWarning {
  size_t frame = 0;
  std::string message;
};

struct FrameReport {
  size_t frame = 0;
  bool keyframe = false;
  bool tracking_ok = true;
  double visible_ratio = 0;
  size_t inliers = 0;
  std::string warning;
  std::optional<lidar::LidarFrameResult> lidar;  // lidar mode: the frame's odometry result
};

/// Called for every keyframe once its masks were applied (for mask overlays).
using KeyframeObserver = std::function<void(size_t frame, const cv::Mat& image, const InstanceMasks& masks,
                                            const DynamicFilterResult& filtered)>;

class Pipeline {
 public:
  /// image_size: size of image_2 (ignored in lidar mode). segmenter may be null (= none).
  Pipeline(const PipelineConfig& config, const KittiCalibration& calib, cv::Size image_size,
           std::unique_ptr<MotionSegmenter> segmenter);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  void process(PipelineFrame frame);
  /// A frame whose data could not be read: its pose is predicted with constant velocity.
  void skipFrame(size_t index, const std::string& reason);
  /// Flushes the last keyframe, waits for segmentation and fusion.
  void finish();

  size_t numFrames() const;
  /// T_world_velo of every frame so far (non-keyframes follow their keyframe's refined pose).
  std::vector<SE3> posesVelodyne() const;
  /// KITTI convention: T_cam0(0)_cam0(i) = Tr * T_world_velo(i) * Tr^-1.
  std::vector<SE3> posesCam0() const;

  const StageTimings& timings() const;   // per-frame stages (main thread)
  const StageTimings& backgroundTimings() const;  // segmentation + fusion (workers); valid after finish()
  const std::vector<FrameReport>& frameReports() const;
  const std::vector<KeyframeReport>& keyframeReports() const;
  /// Frame and keyframe warnings, by frame.
  std::vector<PipelineWarning> warnings() const;

  /// Valid after finish(); null when fuse_map is off.
  const MapFusion* fusion() const;
  /// Everything the dynamic filter removed, in the world frame.
  const PointCloud& removedPointsWorld() const;
  /// Raw keyframe scans and poses (sensor frame) for the DynamicMap_Benchmark export.
  void setKeyframeScanSink(std::function<void(size_t frame, const PointCloud& raw_scan, const SE3& T_world_velo)> sink);
  void setKeyframeObserver(KeyframeObserver observer);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace riw::slam
