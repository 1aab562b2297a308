#pragma once
// Voxel-grid downsampling by spatial hashing: keeps the first point that falls in each cube of
// side `voxel_size` (as KISS-ICP, Vizzo et al. RA-L 2023, Sec. III-B), preserving input order.
#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <vector>

namespace riw::slam::lidar {

/// Integer voxel coordinates packed into 64 bits (21 bits per axis, +-1e6 voxels).
uint64_t voxelKey(const Eigen::Vector3f& p, float inv_voxel_size);

/// Indices (ascending) of the points kept, one per occupied voxel. voxel_size <= 0 keeps all.
/// With a range band, only the points whose distance from the origin lies in [min_range,
/// max_range] take part (non-finite points never do): the first of each voxel among them.
std::vector<uint32_t> voxelDownsampleIndices(const std::vector<Eigen::Vector3f>& points, double voxel_size,
                                             double min_range = 0.0,
                                             double max_range = std::numeric_limits<double>::infinity());

/// The kept points themselves.
std::vector<Eigen::Vector3f> voxelDownsample(const std::vector<Eigen::Vector3f>& points, double voxel_size,
                                             double min_range = 0.0,
                                             double max_range = std::numeric_limits<double>::infinity());

}  // namespace riw::slam::lidar
