#pragma once
// What `riwslam compare` runs and keeps per segmenter (cmd_compare.cpp), shared by its map
// scoring (compare_maps.hpp) and its table, JSON and plots (compare_report.hpp).
#include <riw/slam/map/map_evaluation.hpp>

#include <optional>
#include <string>
#include <vector>

#include "pipeline_runner.hpp"

namespace riw::app {

struct CompareOptions {
  std::string sequence, gt, out = "compare_out", mode = "visual-lidar", config, frames;
  std::string image_variant = "image_2";
  std::vector<std::string> segmenters{"none", "oracle"};
  std::vector<std::string> segmenter_options;
  std::vector<double> lengths_m{100, 200, 300, 400, 500, 600, 700, 800};
  double rpe_delta_m = 100.0;
  double map_tolerance = 0.05, map_max_range = 50.0;
  int overlays = 4;
  bool skip_bad_frames = false;
  bool progress = true;
};

/// SA / DA / AA of one map file, or nothing when the file is absent.
struct MapScore {
  std::string file;
  slam::MapScores scores;
  double voxel = 0;
};

struct SegmenterRun {
  std::string name, dir;
  PipelineRunOutput run;
  std::vector<size_t> fused_frames;  // the frames whose scans are in the map
  std::optional<MapScore> cleaned, accumulated;
  std::optional<MapScore> cleaned_view;  // map_cleaned.pcd, ground truth inside camera 2's view
  // DynamicMap_Benchmark's rule (raw ground-truth points, kept when a map point lies within
  // --map-tolerance) for the voxel map and the full-resolution map.
  std::optional<MapScore> cleaned_raw_rule, full;
};

}  // namespace riw::app
