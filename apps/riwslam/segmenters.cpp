#include "segmenters.hpp"

#include <riw/lidar_motion/lidar_motion_segmenter.hpp>
#include <riw/segmentation/union_segmenter.hpp>

#ifdef RIW_HAVE_RIWNET
#include <riw/riwnet/torchscript_segmenter.hpp>  // registerSegmenters
#endif

namespace riw::app {

SegmenterRegistry makeSegmenterRegistry() {
  SegmenterRegistry r = SegmenterRegistry::withBuiltins();
  lidar_motion::registerSegmenters(r);
#ifdef RIW_HAVE_RIWNET
  riwnet::registerSegmenters(r);
#endif
  registerUnionSegmenter(r);  // last: its members come from a copy of the registry as it is now
  return r;
}

}  // namespace riw::app
