#include "segmenters.hpp"

#include <riw/core/error.hpp>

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

SegmenterOptions parseSegmenterOptions(const std::vector<std::string>& items) {
  SegmenterOptions o;
  for (const auto& item : items) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) throw Error("--segmenter-option expects KEY=VALUE, got '" + item + "'");
    o[item.substr(0, eq)] = item.substr(eq + 1);
  }
  return o;
}

}  // namespace riw::app
