#pragma once
// The scans a lidar-motion segmenter keeps by frame index, each with what the motion tests build
// from it: its range image (ICP pairing and see-through votes) and its column index (the
// cluster-shift test). With every frame a keyframe (segment-eval), frame t+1's image serves
// keyframe t as the next scan, t+2 as the previous one and t+4 .. t+12 as a far neighbour: one
// image a keyframe instead of five. A kept scan is a copy; the caller's scan for a frame replaces
// it when their points differ (another sequence), so a frame index alone is never trusted.
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>
#include <riw/lidar_motion/cluster_shift.hpp>
#include <riw/lidar_motion/projective_alignment.hpp>

#include <map>
#include <memory>
#include <optional>
#include <vector>

namespace riw::lidar_motion {

class ScanStore {
 public:
  struct Entry {
    PointCloud scan;                     // positions only
    std::optional<SE3> T_world;          // set when it was a keyframe: a far neighbour for later ones
    std::optional<SE3> T_this_previous;  // frame-1's pose in this frame, refined by keyframe frame-1's ICP
    std::vector<Eigen::Vector3f> moving;  // as a keyframe: the points its tests (not tracking) found moving
    std::unique_ptr<NeighbourImage> image;  // built on first use
    LazyColumnIndex index{scan};
    Entry() = default;
    Entry(const Entry&) = delete;  // image and index point at `scan`: the entry stays put
    Entry& operator=(const Entry&) = delete;
  };

  ScanStore(const slam::RangeImageGeometry& geometry, ProjectiveAlignmentConfig config);

  /// The entry of `frame`, holding a copy of `scan`: the kept one when its points are the same
  /// (`kept` true), else a fresh one (what was kept under that frame is dropped).
  Entry& hold(size_t frame, const PointCloud& scan, bool* kept = nullptr);
  /// The entry of `frame`, or null.
  Entry* find(size_t frame);
  /// The entry's range image, built on first use (from an evicted entry's buffers when any).
  NeighbourImage& image(Entry& entry);
  /// Drops the entries of frames before `frame`.
  void dropBefore(size_t frame);
  void clear();
  std::map<size_t, Entry>& entries() { return entries_; }

 private:
  slam::RangeImageGeometry geometry_;
  ProjectiveAlignmentConfig config_;
  std::map<size_t, Entry> entries_;  // node-based: an entry's scan stays where its image points
  // Evicted entries' buffers, recycled rather than freed: a fresh 3.4 MB image or 1.4 MB copy of
  // a scan faults its pages in, which on this VM cost more than filling them.
  std::vector<std::unique_ptr<NeighbourImage>> spare_images_;
  std::vector<std::vector<Eigen::Vector3f>> spare_points_;

  void recycle(Entry& entry);
};

}  // namespace riw::lidar_motion
