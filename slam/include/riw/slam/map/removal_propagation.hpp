#pragma once
// Downward propagation of the visibility check's removals: a car's lowest part (wheels, sills,
// the bumper's underside) lies within a pixel of the road in every range image, so a
// see-through test cannot tell it from the road (Removert, Kim & Kim, IROS 2020, Sec. III-C
// notes the same loss near the ground) while the body above it is removed. Map voxels in the
// xy columns of (and around) a removed voxel, at most max_drop below it, are removed too when
// they are eligible (caller: occupied, low above the ground, not strict ground).
#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace riw::slam {

struct PropagationParams {
  double voxel = 0.1;     // m, the map voxel (points are one per voxel)
  double max_drop = 0.5;  // m below a removed voxel
  int radius_cells = 0;   // xy neighbourhood: 0 = the same column, 1 = the 3 x 3 columns
};

/// Sets removed[i] = 1 for eligible points below removed ones; returns how many it set.
/// Only the removals given seed the walk (newly removed points do not propagate further).
size_t propagateRemovalDown(const std::vector<Eigen::Vector3f>& points, const std::vector<uint8_t>& eligible,
                            std::vector<uint8_t>& removed, const PropagationParams& params);

}  // namespace riw::slam
