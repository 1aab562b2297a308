#pragma once
// The segmenter registry the CLI uses: built-ins plus the LibTorch ones when compiled in.
#include <riw/segmentation/motion_segmenter.hpp>

namespace riw::app {
SegmenterRegistry makeSegmenterRegistry();
/// Parses "key=value" strings (from --segmenter-option) into options; throws on a bad item.
SegmenterOptions parseSegmenterOptions(const std::vector<std::string>& items);
/// Options for a segmenter that runs beside the pipeline (run, compare): the LibTorch segmenters
/// (riwnet, torchscript) get threads = half the cores, at least 1, unless the user set threads, so
/// their intra-op threads and the pipeline's (tracking + LiDAR mapping, fusion) do not
/// oversubscribe the machine: with 2 LibTorch threads beside the pipeline on 2 cores, OpenMP's
/// spin-waiting made RiWNet 7x slower (4.4 s instead of 0.63 s a keyframe pair, loaded machine).
SegmenterOptions pipelineSegmenterOptions(const std::string& name, SegmenterOptions options);
}  // namespace riw::app
