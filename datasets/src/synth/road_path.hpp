#pragma once
// Road centre lines built from straight and circular-arc segments, evaluated exactly at an
// arc length s (closed paths wrap, open paths extend straight beyond their ends), and the road
// cross-section (lanes, parking strips, sidewalks) on top of them.
#include <Eigen/Core>
#include <utility>
#include <vector>

namespace riw::synth {

/// A point of a centre line: position, heading (rad, from +x towards +y) and signed curvature
/// (1/m, positive turning left).
struct PathPoint {
  Eigen::Vector2d p;
  double heading = 0;
  double curvature = 0;
  /// Unit vector to the left of the direction of travel.
  Eigen::Vector2d left() const { return {-std::sin(heading), std::cos(heading)}; }
  /// Point at lateral offset `lateral` (m, positive to the left).
  Eigen::Vector2d offset(double lateral) const { return p + lateral * left(); }
};

class RoadPath {
 public:
  RoadPath(const Eigen::Vector2d& start, double heading);
  RoadPath& straight(double length);
  /// Arc of `radius` turning by `angle` (rad, positive = left).
  RoadPath& arc(double radius, double angle);
  /// Marks the path as a loop (its end should meet its start).
  RoadPath& close();

  double length() const { return length_; }
  bool closed() const { return closed_; }
  /// Exact evaluation at arc length s.
  PathPoint at(double s) const;
  /// Arc lengths of samples every `step` metres, covering [0, length] (ends included).
  std::vector<double> samples(double step) const;
  /// Nearest centre-line point (to ~step accuracy, refined): returns s and the signed
  /// lateral offset of q (positive left).
  void project(const Eigen::Vector2d& q, double& s, double& lateral) const;
  /// Wraps s into [0, length) for a closed path; identity for an open one.
  double wrap(double s) const;

 private:
  struct Segment {
    double s0, length;
    Eigen::Vector2d p0;
    double heading0;
    double curvature;  // 0 = straight
  };
  PathPoint evalSegment(const Segment& seg, double ds) const;
  std::vector<Segment> segments_;
  Eigen::Vector2d end_;
  double end_heading_;
  double length_ = 0;
  bool closed_ = false;
  mutable std::vector<Eigen::Vector2d> coarse_;  // lazy samples every 2 m for project()
                                                // (generation is single-threaded)
  double coarse_step_ = 2.0;
};

/// A road: centre line + cross section. Lateral layout from the centre line outwards on each
/// side: `lanes` driving lanes, an optional parking strip, a kerb and a sidewalk.
struct Road {
  explicit Road(RoadPath p) : path(std::move(p)) {}
  RoadPath path;
  int lanes = 1;                // per direction
  double lane_width = 3.5;      // m
  double parking_width = 0.0;   // m, each side (0 = none)
  double sidewalk_width = 0.0;  // m, each side (0 = none)
  double kerb_height = 0.15;    // m
  bool highway = false;         // median barrier + guard rails instead of sidewalks
  /// Arc-length intervals where another road crosses (no kerbs, markings, parked cars).
  std::vector<Eigen::Vector2d> crossings;

  double carriageHalfWidth() const { return lanes * lane_width + parking_width; }
  double totalHalfWidth() const { return carriageHalfWidth() + sidewalk_width; }
  /// Lateral offset of driving lane k (0 = next to the centre line) in direction `forward`.
  double laneOffset(int k, bool forward) const {
    const double o = (k + 0.5) * lane_width;
    return forward ? -o : o;  // right-hand traffic: forward lanes right of the centre line
  }
  bool inCrossing(double s, double margin = 0.0) const;
};

}  // namespace riw::synth
