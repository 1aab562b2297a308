#pragma once
// The segmenter registry the CLI uses: built-ins plus the LibTorch ones when compiled in.
#include <riw/segmentation/motion_segmenter.hpp>

namespace riw::app {
SegmenterRegistry makeSegmenterRegistry();
/// Parses "key=value" strings (from --segmenter-option) into options; throws on a bad item.
SegmenterOptions parseSegmenterOptions(const std::vector<std::string>& items);
}  // namespace riw::app
