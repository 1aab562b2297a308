#include <riw/slam/lidar/features.hpp>
#include <riw/slam/lidar/voxel_filter.hpp>

#include <tbb/parallel_for.h>

#include <algorithm>


namespace riw::slam::lidar {
namespace {

enum Label : int8_t { kUnlabelled = 0, kLessSharp = 1, kSharp = 2, kFlat = -1 };

/// Marks points that can't be trusted (Fig. 4 of the paper) as already picked:
/// (b) points on the far side of a depth discontinuity, which may be occluded next sweep, and
/// (a) points on surfaces nearly parallel to the beam, whose ring neighbours are far away.
void rejectUnreliable(const Eigen::Vector3f* p, int n, const FeatureConfig& c, std::vector<uint8_t>& picked) {
  const int k = c.neighbours;
  for (int i = k; i < n - k - 1; ++i) {
    const float gap_sq = (p[i + 1] - p[i]).squaredNorm();
    if (gap_sq > c.occlusion_sq_gap) {
      const float d1 = p[i].norm(), d2 = p[i + 1].norm();
      if (d1 > d2) {
        // p[i] is behind p[i + 1]: compare at equal depth to tell a real gap from a slope.
        if ((p[i + 1] - p[i] * (d2 / d1)).norm() / d2 < c.occlusion_ratio)
          for (int l = 0; l <= k; ++l) picked[i - l] = 1;
      } else {
        if ((p[i + 1] * (d1 / d2) - p[i]).norm() / d1 < c.occlusion_ratio)
          for (int l = 1; l <= k + 1; ++l) picked[i + l] = 1;
      }
    }
    const float prev_sq = (p[i] - p[i - 1]).squaredNorm();
    const float range_sq = p[i].squaredNorm();
    if (gap_sq > c.parallel_ratio * range_sq && prev_sq > c.parallel_ratio * range_sq) picked[i] = 1;
  }
}

/// Suppresses the neighbours of a picked point along the ring while they stay close together.
void suppressNeighbours(const Eigen::Vector3f* p, int n, int i, const FeatureConfig& c, std::vector<uint8_t>& picked) {
  picked[i] = 1;
  for (int l = 1; l <= c.neighbours && i + l < n; ++l) {
    if ((p[i + l] - p[i + l - 1]).squaredNorm() > c.suppress_sq_dist) break;
    picked[i + l] = 1;
  }
  for (int l = 1; l <= c.neighbours && i - l >= 0; ++l) {
    if ((p[i - l] - p[i - l + 1]).squaredNorm() > c.suppress_sq_dist) break;
    picked[i - l] = 1;
  }
}

/// Calls visit(i) for the candidates in `before` order until it returns false. Only a few are
/// usually needed, so the order is established on a growing prefix (nth_element + sort).
template <typename Before, typename Visit>
void visitInOrder(std::vector<int>& candidates, Before before, Visit visit) {
  size_t sorted = 0;
  for (size_t j = 0; j < candidates.size(); ++j) {
    if (j == sorted) {
      const size_t upto = std::min(candidates.size(), std::max<size_t>(4 * sorted, 32));
      std::nth_element(candidates.begin() + sorted, candidates.begin() + (upto - 1), candidates.end(), before);
      std::sort(candidates.begin() + sorted, candidates.begin() + upto, before);
      sorted = upto;
    }
    if (!visit(candidates[j])) return;
  }
}

/// Features of one ring; less_flat is filled before its voxel filter.
void extractRing(const Eigen::Vector3f* p, const float* t, int n, const FeatureConfig& c, LoamFeatures& out) {
  const int k = c.neighbours;
  if (n < 2 * k + 1 + c.sectors) return;
  std::vector<float> curvature(n, 0.f);
  for (int i = k; i < n - k; ++i) curvature[i] = static_cast<float>(smoothness(p, i, k));
  std::vector<uint8_t> picked(n, 0);
  std::vector<int8_t> label(n, kUnlabelled);
  rejectUnreliable(p, n, c, picked);

  std::vector<int> candidates;
  for (int s = 0; s < c.sectors; ++s) {
    const int begin = k + (n - 2 * k) * s / c.sectors;
    const int end = k + (n - 2 * k) * (s + 1) / c.sectors;
    if (end <= begin) continue;

    // Edges: the sharpest points above the threshold, sharpest first.
    candidates.clear();
    for (int i = begin; i < end; ++i)
      if (curvature[i] > c.edge_threshold) candidates.push_back(i);
    int sharp = 0;
    visitInOrder(candidates, [&](int a, int b) { return curvature[a] > curvature[b]; }, [&](int i) {
      if (picked[i]) return true;
      if (++sharp > c.max_less_sharp) return false;
      label[i] = sharp <= c.max_sharp ? kSharp : kLessSharp;
      if (label[i] == kSharp) out.sharp.push(p[i], t[i]);
      out.less_sharp.push(p[i], t[i]);
      suppressNeighbours(p, n, i, c, picked);
      return true;
    });
    // Planes: the flattest points below the threshold.
    candidates.clear();
    for (int i = begin; i < end; ++i)
      if (curvature[i] < c.plane_threshold) candidates.push_back(i);
    int flat = 0;
    visitInOrder(candidates, [&](int a, int b) { return curvature[a] < curvature[b]; }, [&](int i) {
      if (picked[i]) return true;
      label[i] = kFlat;
      out.flat.push(p[i], t[i]);
      suppressNeighbours(p, n, i, c, picked);
      return ++flat < c.max_flat;
    });
    // Everything in the sector that is not an edge is a candidate planar point for mapping.
    for (int i = begin; i < end; ++i)
      if (label[i] <= kUnlabelled && curvature[i] < c.plane_threshold) out.less_flat.push(p[i], t[i]);
  }
}

}  // namespace

double smoothness(const Eigen::Vector3f* ring, int i, int k) {
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  for (int j = 1; j <= k; ++j) sum += ring[i - j] + ring[i + j];
  sum -= static_cast<float>(2 * k) * ring[i];
  return static_cast<double>(sum.squaredNorm());
}

LoamFeatures extractFeatures(const RingScan& scan, const FeatureConfig& config) {
  // Rings are independent: extract in parallel, merge in ring order (deterministic output).
  const size_t rings = scan.numRings();
  std::vector<LoamFeatures> per_ring(rings);
  tbb::parallel_for(size_t{0}, rings, [&](size_t r) {
    const uint32_t b = scan.ring_begin[r], e = scan.ring_begin[r + 1];
    extractRing(scan.points.data() + b, scan.time.data() + b, static_cast<int>(e - b), config, per_ring[r]);
  });
  LoamFeatures out;
  FeatureSet less_flat_raw;
  auto append = [](FeatureSet& to, const FeatureSet& from) {
    to.points.insert(to.points.end(), from.points.begin(), from.points.end());
    to.time.insert(to.time.end(), from.time.begin(), from.time.end());
  };
  for (const LoamFeatures& f : per_ring) {
    append(out.sharp, f.sharp);
    append(out.less_sharp, f.less_sharp);
    append(out.flat, f.flat);
    append(less_flat_raw, f.less_flat);
  }
  for (uint32_t i : voxelDownsampleIndices(less_flat_raw.points, config.less_flat_voxel))
    out.less_flat.push(less_flat_raw.points[i], less_flat_raw.time[i]);
  return out;
}

}  // namespace riw::slam::lidar
