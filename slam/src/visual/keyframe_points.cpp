#include <riw/slam/visual/keyframe_points.hpp>

namespace riw::visual {

KeyframePoints makeKeyframePoints(const ImagePyramid& pyramid, const PinholeCamera& camera,
                                  const std::vector<SelectedPoint>& points) {
  KeyframePoints kp;
  const int levels = pyramid.levels();
  kp.xyz.reserve(points.size());
  kp.uv.reserve(points.size());
  kp.ref.assign(levels, std::vector<PatternValues>(points.size()));
  kp.valid.assign(levels, std::vector<uint8_t>(points.size(), 0));
  for (size_t i = 0; i < points.size(); ++i) {
    const SelectedPoint& p = points[i];
    kp.xyz.push_back(camera.backProject(p.u, p.v, p.depth).cast<float>());
    kp.uv.emplace_back(p.u, p.v);
    for (int l = 0; l < levels; ++l) {
      const float s = 1.0f / static_cast<float>(1 << l);
      const float ul = (p.u + 0.5f) * s - 0.5f, vl = (p.v + 0.5f) * s - 0.5f;
      if (!pyramid.inside(l, ul, vl, kPatternPadding + 1.0f)) continue;
      kp.valid[l][i] = 1;
      for (int k = 0; k < kPatternSize; ++k)
        kp.ref[l][i][k] = pyramid.sample(l, ul + kPattern[k][0], vl + kPattern[k][1])[0];
    }
  }
  return kp;
}

}  // namespace riw::visual
