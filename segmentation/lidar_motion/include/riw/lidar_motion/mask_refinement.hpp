#pragma once
// Image instance masks cut to the LiDAR object they cover. A network's mask of a car is a blob
// at a quarter of the input resolution: on real images it spills onto the road, the guardrail and
// the wall behind the car, and those are the points the pipeline then strips from the scan. With
// the keyframe's scan, each mask keeps the image support of one non-ground Euclidean cluster, the
// one with most returns in the mask (weighted by the share of the cluster the mask holds): pixels
// whose nearest return belongs to another cluster or to the ground are cut; pixels without a
// return (windows, gaps between beams) stay within the box of the object's returns. Flat, level
// clusters count as ground. A mask with too few returns on objects is dropped when it lies on
// the ground (road markings) and left as the network drew it otherwise (too far, above the beams).
#include <riw/core/camera.hpp>
#include <riw/core/point_cloud.hpp>
#include <riw/slam/dynamic/ground.hpp>

#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

namespace riw::lidar_motion {

struct MaskRefinementConfig {
  slam::GroundConfig ground;
  int camera = 2;                  // KITTI camera of the masks
  double min_depth = 1.0;          // m in front of the camera; nearer returns are not projected
  double max_range = 80.0;         // m; farther returns own their pixels but are never an object
  double cluster_tolerance = 0.5;  // m (voxel connectivity, slam::VoxelClusterer)
  // Image footprint of one return (half sizes, px): HDL-64E beams are 0.08 deg apart along a row
  // and about 0.4 deg between rows, 1 x 5 px at KITTI's focal length (718 px).
  int splat_half_width = 1, splat_half_height = 3;
  size_t min_support_points = 10;  // returns on objects a mask needs to be cut
  // A mask with fewer has at least min_points_to_judge returns of which fewer than
  // min_object_share lie on objects: it lies on the road and is dropped.
  size_t min_points_to_judge = 30;
  double min_object_share = 0.2;
  // The mask grows to the whole cluster's support when at least grow_share of the cluster's
  // in-image returns are already inside it and the cluster is object-sized (footprint diagonal,
  // height), as the pipeline's cluster step removes a car that its mask covers in part.
  double grow_share = 0.5;
  double max_extent = 7.5, max_height = 3.5;  // m
  // A cluster is road that the ground classification left (a banked or sloped carriageway,
  // kitti-mini 01's hatched ramp) when it stands lower than min_object_height or lies within
  // surface_max_deviation of a plane tilted less than surface_max_tilt: it counts as ground.
  double min_object_height = 0.2;       // m
  double surface_max_deviation = 0.15;  // m
  double surface_max_tilt = 0.35;       // rad (20 deg)
};

struct MaskRefinementCounts {
  size_t instances = 0;    // masks given
  size_t cut = 0;          // cut to their cluster
  size_t grown = 0;        // of them, grown to the whole cluster
  size_t dropped = 0;      // on the ground
  size_t unsupported = 0;  // too few non-ground returns: unchanged

  MaskRefinementCounts& operator+=(const MaskRefinementCounts& o) {
    instances += o.instances, cut += o.cut, grown += o.grown, dropped += o.dropped, unsupported += o.unsupported;
    return *this;
  }
};

/// The scan points of the object each cut instance kept (its cluster), by instance id.
using MaskObjects = std::map<uint16_t, std::vector<uint32_t>>;

/// `masks` (CV_16UC1 ids of the camera's image) refined with `scan` (velodyne frame); ids and
/// scores are kept, a dropped instance loses its score. Instances overlap nowhere in the
/// result: where two grow over one pixel, the higher score keeps it. moving_points are copied.
/// `objects`, when given, receives the cluster of every cut instance that kept pixels.
InstanceMasks refineMasksWithScan(const InstanceMasks& masks, const PointCloud& scan, const KittiCalibration& calib,
                                  const MaskRefinementConfig& config = {}, MaskRefinementCounts* counts = nullptr,
                                  MaskObjects* objects = nullptr);

}  // namespace riw::lidar_motion
