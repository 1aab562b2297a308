#pragma once
// The segmenter registry the CLI uses: built-ins plus the LibTorch ones when compiled in.
#include <riw/segmentation/motion_segmenter.hpp>

namespace riw::app {
SegmenterRegistry makeSegmenterRegistry();
}  // namespace riw::app
