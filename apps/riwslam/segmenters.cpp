#include "segmenters.hpp"

#ifdef RIW_HAVE_RIWNET
#include <riw/riwnet/torchscript_segmenter.hpp>  // registerSegmenters
#endif

namespace riw::app {

SegmenterRegistry makeSegmenterRegistry() {
  SegmenterRegistry r = SegmenterRegistry::withBuiltins();
#ifdef RIW_HAVE_RIWNET
  riwnet::registerSegmenters(r);
#endif
  return r;
}

}  // namespace riw::app
