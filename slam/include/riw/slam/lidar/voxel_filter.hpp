#pragma once
// Voxel-grid downsampling by spatial hashing: keeps the first point that falls in each cube of
// side `voxel_size` (as KISS-ICP, Vizzo et al. RA-L 2023, Sec. III-B), preserving input order.
#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace riw::slam::lidar {

/// Integer voxel coordinates packed into 64 bits (21 bits per axis, +-1e6 voxels).
uint64_t voxelKey(const Eigen::Vector3f& p, float inv_voxel_size);

/// Indices (ascending) of the points kept, one per occupied voxel. voxel_size <= 0 keeps all.
std::vector<uint32_t> voxelDownsampleIndices(const std::vector<Eigen::Vector3f>& points, double voxel_size);

/// The kept points themselves.
std::vector<Eigen::Vector3f> voxelDownsample(const std::vector<Eigen::Vector3f>& points, double voxel_size);

}  // namespace riw::slam::lidar
