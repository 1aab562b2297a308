#include "road_path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace riw::synth {

RoadPath::RoadPath(const Eigen::Vector2d& start, double heading) : end_(start), end_heading_(heading) {}

RoadPath& RoadPath::straight(double length) {
  segments_.push_back({length_, length, end_, end_heading_, 0.0});
  length_ += length;
  end_ = evalSegment(segments_.back(), length).p;
  coarse_.clear();
  return *this;
}

RoadPath& RoadPath::arc(double radius, double angle) {
  const double len = radius * std::abs(angle);
  segments_.push_back({length_, len, end_, end_heading_, (angle >= 0 ? 1.0 : -1.0) / radius});
  length_ += len;
  const PathPoint e = evalSegment(segments_.back(), len);
  end_ = e.p;
  end_heading_ = e.heading;
  coarse_.clear();
  return *this;
}

RoadPath& RoadPath::close() {
  closed_ = true;
  return *this;
}

PathPoint RoadPath::evalSegment(const Segment& seg, double ds) const {
  PathPoint out;
  const double k = seg.curvature;
  if (k == 0.0) {
    out.p = seg.p0 + ds * Eigen::Vector2d(std::cos(seg.heading0), std::sin(seg.heading0));
    out.heading = seg.heading0;
  } else {
    const double h = seg.heading0 + k * ds;
    out.p = seg.p0 + Eigen::Vector2d(std::sin(h) - std::sin(seg.heading0), -std::cos(h) + std::cos(seg.heading0)) / k;
    out.heading = h;
  }
  out.curvature = k;
  return out;
}

double RoadPath::wrap(double s) const {
  if (!closed_ || length_ <= 0) return s;
  s = std::fmod(s, length_);
  return s < 0 ? s + length_ : s;
}

PathPoint RoadPath::at(double s) const {
  if (segments_.empty()) return {end_, end_heading_, 0.0};
  s = wrap(s);
  if (s <= 0.0 && !closed_) {  // extend straight before the start
    const Segment& f = segments_.front();
    PathPoint p = evalSegment(f, 0.0);
    p.p += s * Eigen::Vector2d(std::cos(p.heading), std::sin(p.heading));
    p.curvature = 0;
    return p;
  }
  if (s >= length_) {
    const Segment& l = segments_.back();
    PathPoint p = evalSegment(l, l.length);
    p.p += (s - length_) * Eigen::Vector2d(std::cos(p.heading), std::sin(p.heading));
    p.curvature = 0;
    return p;
  }
  auto it = std::upper_bound(segments_.begin(), segments_.end(), s,
                             [](double v, const Segment& seg) { return v < seg.s0; });
  const Segment& seg = *(it - 1);
  return evalSegment(seg, s - seg.s0);
}

std::vector<double> RoadPath::samples(double step) const {
  std::vector<double> out;
  const int n = std::max(1, static_cast<int>(std::ceil(length_ / step)));
  for (int i = 0; i <= n; ++i) out.push_back(length_ * i / n);
  return out;
}

void RoadPath::project(const Eigen::Vector2d& q, double& s_out, double& lateral) const {
  auto& coarse = coarse_;
  const int n = std::max(1, static_cast<int>(std::ceil(length_ / coarse_step_)));
  if (coarse.empty())
    for (int i = 0; i <= n; ++i) coarse.push_back(at(length_ * i / n).p);
  size_t best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < coarse.size(); ++i) {
    const double d = (coarse[i] - q).squaredNorm();
    if (d < best_d) best_d = d, best = i;
  }
  // Refine with a few Newton steps on the tangent component.
  double s = length_ * static_cast<double>(best) / n;
  for (int it = 0; it < 4; ++it) {
    const PathPoint p = at(s);
    const Eigen::Vector2d t(std::cos(p.heading), std::sin(p.heading));
    s += (q - p.p).dot(t);
    if (!closed_) s = std::clamp(s, 0.0, length_);
  }
  s = wrap(s);
  const PathPoint p = at(s);
  s_out = s;
  lateral = (q - p.p).dot(p.left());
}

bool Road::inCrossing(double s, double margin) const {
  for (const auto& c : crossings)
    if (s >= c.x() - margin && s <= c.y() + margin) return true;
  if (path.closed()) {
    const double L = path.length();
    for (const auto& c : crossings)
      if ((s + L >= c.x() - margin && s + L <= c.y() + margin) || (s - L >= c.x() - margin && s - L <= c.y() + margin))
        return true;
  }
  return false;
}

}  // namespace riw::synth
