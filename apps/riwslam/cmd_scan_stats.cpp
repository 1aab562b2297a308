// riwslam scan-stats: how much of a sequence's LiDAR scans is ground and how planar that ground
// is (riw/slam/lidar/ground_statistics.hpp), the same measurement for real and synthetic scans.
//   riwslam scan-stats --sequence DIR/sequences/XX [--frames N] [--step K] [--json]
#include <riw/core/error.hpp>
#include <riw/core/progress.hpp>
#include <riw/core/text_table.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/slam/lidar/ground_statistics.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <iostream>
#include <cstdio>
#include <memory>

#include "commands.hpp"

namespace riw::app {
namespace {

struct ScanStatsOptions {
  std::string sequence;
  size_t frames = 0;  // 0 = all
  size_t step = 1;
  double max_range = 50.0;
  double cell = 2.0;
  bool json = false;
  bool progress = true;
};

/// Mean, over the frames, of the reflectance of ground and of non-ground points (the synthetic
/// LiDAR's remission model is compared with the real one the same way).
struct Remission {
  double ground_sum = 0, other_sum = 0;
  size_t ground_n = 0, other_n = 0;
};

int runScanStats(const ScanStatsOptions& o) {
  const KittiSequence seq = KittiSequence::open(o.sequence, "", false);
  if (!seq.hasVelodyne()) throwFileError(o.sequence + "/velodyne", 0, "no velodyne scans");
  const size_t end = o.frames > 0 ? std::min(o.frames, seq.size()) : seq.size();
  slam::GroundStatsConfig cfg;
  cfg.max_range = o.max_range;
  cfg.cell_size = o.cell;
  std::vector<slam::GroundStats> per_frame;
  Remission rem;
  double ground_share_min = 1.0, ground_share_max = 0.0;
  Progress progress("scan-stats " + seq.name(), (end + o.step - 1) / o.step, o.progress && !o.json);
  for (size_t i = 0; i < end; i += o.step) {
    const PointCloud scan = kitti::readVelodyne(seq.velodynePath(i));
    std::vector<uint8_t> flags;
    slam::GroundStats st = slam::groundStatistics(scan, cfg, &flags);
    ground_share_min = std::min(ground_share_min, st.ground_share);
    ground_share_max = std::max(ground_share_max, st.ground_share);
    for (size_t k = 0; k < scan.size() && k < scan.intensity.size(); ++k) {
      if (flags[k] == slam::kNotAnalysed) continue;
      const bool g = flags[k] == slam::kGround;
      (g ? rem.ground_sum : rem.other_sum) += scan.intensity[k];
      ++(g ? rem.ground_n : rem.other_n);
    }
    per_frame.push_back(std::move(st));
    progress.tick();
  }
  progress.done();
  const slam::GroundStats all = slam::combineGroundStatistics(per_frame);
  const double rem_ground = rem.ground_n ? rem.ground_sum / static_cast<double>(rem.ground_n) : 0.0;
  const double rem_other = rem.other_n ? rem.other_sum / static_cast<double>(rem.other_n) : 0.0;
  const double pts = per_frame.empty() ? 0.0 : static_cast<double>(all.points) / static_cast<double>(per_frame.size());
  if (o.json) {
    nlohmann::json j = {{"sequence", o.sequence},
                        {"frames", per_frame.size()},
                        {"max_range_m", o.max_range},
                        {"cell_size_m", o.cell},
                        {"points_per_frame", pts},
                        {"ground_share", all.ground_share},
                        {"ground_share_min", ground_share_min},
                        {"ground_share_max", ground_share_max},
                        {"ground_rms_m", all.residual_rms_m},
                        {"cell_rms_median_m", all.cell_rms_median_m},
                        {"tilt_median_deg", all.tilt_median_deg},
                        {"ground_cells_per_frame", per_frame.empty() ? 0.0 : static_cast<double>(all.cells) / per_frame.size()},
                        {"remission_ground_mean", rem_ground},
                        {"remission_other_mean", rem_other}};
    std::printf("%s\n", j.dump(1).c_str());
    return 0;
  }
  TextTable table({"sequence", "frames", "pts/frame", "ground%", "rms[cm]", "cellrms", "tilt", "rem_gnd", "rem_oth"});
  table.setFirstColumnWidth(28);
  table.addRow({seq.name(), std::to_string(per_frame.size()), TextTable::number(pts, 0),
                TextTable::number(100.0 * all.ground_share, 1), TextTable::number(100.0 * all.residual_rms_m, 2),
                TextTable::number(100.0 * all.cell_rms_median_m, 2), TextTable::number(all.tilt_median_deg, 2),
                TextTable::number(rem_ground, 3), TextTable::number(rem_other, 3)});
  std::cout << table.render();
  return 0;
}

}  // namespace

Command addScanStatsCommand(CLI::App& root) {
  auto o = std::make_shared<ScanStatsOptions>();
  Command c;
  c.cli = root.add_subcommand("scan-stats",
                              "Ground share and ground roughness (RMS to local 2 m planes) of a sequence's LiDAR scans");
  CLI::App* s = c.cli;
  s->add_option("--sequence", o->sequence, "KITTI sequence directory (DIR/sequences/XX)")->required();
  s->add_option("--frames", o->frames, "Only the first N frames (0 = all)")->capture_default_str();
  s->add_option("--step", o->step, "Every K-th frame")->check(CLI::PositiveNumber)->capture_default_str();
  s->add_option("--max-range", o->max_range, "Analysed xy range (m)")->check(CLI::Range(2.0, 200.0))->capture_default_str();
  s->add_option("--cell", o->cell, "Plane-fit cell size (m)")->check(CLI::Range(0.2, 20.0))->capture_default_str();
  s->add_flag("--json", o->json, "Print JSON instead of the table");
  s->add_flag("!--no-progress", o->progress, "No progress line");
  c.run = [o] { return runScanStats(*o); };
  return c;
}

}  // namespace riw::app
