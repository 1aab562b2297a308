#pragma once
// Motion compensation of a sweep under constant velocity (LOAM, Zhang & Singh 2014, Sec. V-B,
// the linear interpolation of the sweep's motion): a point measured at sweep time s is moved
// to the reference time s_ref with the fraction (s - s_ref) of the sweep's motion.
#include <riw/core/se3.hpp>

#include <Eigen/Core>
#include <vector>

namespace riw::slam::lidar {

/// The pose at sweep fraction f of `motion` (T_ref_end over one sweep): slerp of the rotation
/// and linear translation; f may be negative (before the reference).
SE3 interpolateMotion(const SE3& motion, double f);

/// out[i] = interpolateMotion(motion, time[i] - reference) * points[i], in double precision.
/// motion = T_prev^-1 * T_curr is the sensor motion over the previous sweep period.
void deskewPoints(const std::vector<Eigen::Vector3f>& points, const std::vector<float>& time, const SE3& motion,
                  double reference, std::vector<Eigen::Vector3d>& out);

}  // namespace riw::slam::lidar
