// riwslam eval: KITTI devkit metric, RPE and ATE of one or more estimates against ground truth.
//   riwslam eval --gt GT.txt --est EST.txt [--est NAME=FILE ...] [--json] [--plot DIR]
// Every input is read and checked before anything is written: bad input leaves no output.
#include <riw/core/error.hpp>
#include <riw/core/log.hpp>
#include <riw/core/timing.hpp>
#include <riw/datasets/kitti_io.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <set>

#include "commands.hpp"
#include "eval_report.hpp"

namespace riw::app {

namespace {

struct EvalOptions {
  std::string gt;
  std::vector<std::string> estimates;  // FILE or NAME=FILE
  bool json = false;
  std::string plot_dir;
  double rpe_delta_m = 100.0;
  std::vector<double> lengths_m{100, 200, 300, 400, 500, 600, 700, 800};
  bool sim3 = false;
};

/// "NAME=FILE" -> (NAME, FILE); "FILE" -> (stem of FILE, FILE). A '=' inside a path (after a
/// '/') or in an existing file's name does not split.
std::pair<std::string, std::string> parseEstimateSpec(const std::string& spec) {
  const auto eq = spec.find('=');
  const bool named = eq != std::string::npos && eq > 0 && spec.find('/') > eq && !std::filesystem::exists(spec);
  if (named) return {spec.substr(0, eq), spec.substr(eq + 1)};
  return {std::filesystem::path(spec).stem().string(), spec};
}

/// Line number of the k-th (1-based) non-blank line of a file, or one past the last line when
/// the file has fewer; only used to point at the line where two pose files stop matching.
long lineOfPose(const std::string& path, size_t k) {
  std::ifstream in(path);
  std::string line;
  long lineno = 0;
  size_t seen = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (++seen == k) return lineno;
  }
  return lineno + 1;
}

slam::Trajectory loadEstimate(const std::string& file, const std::string& gt_file, size_t gt_poses) {
  slam::Trajectory poses = kitti::readPoses(file);
  if (poses.size() > gt_poses)
    throwFileError(file, lineOfPose(file, gt_poses + 1),
                   "pose " + std::to_string(gt_poses + 1) + " has no ground truth (" + baseName(gt_file) + " has " +
                       std::to_string(gt_poses) + " poses)");
  if (poses.size() < gt_poses)
    throwFileError(file, lineOfPose(file, poses.size() + 1),
                   "ends after " + std::to_string(poses.size()) + " poses, but " + baseName(gt_file) + " has " +
                       std::to_string(gt_poses));
  return poses;
}

int runEval(const EvalOptions& opt) {
  EvalReportInput in;
  std::set<std::string> names;
  for (const std::string& spec : opt.estimates) {
    EvaluatedEstimate e;
    std::tie(e.name, e.file) = parseEstimateSpec(spec);
    if (e.name.empty() || !names.insert(e.name).second) {  // a usage error: exit code 2
      std::fprintf(stderr, "error: --est %s: the name '%s' is %s; name the estimates with --est NAME=FILE\n",
                   spec.c_str(), e.name.c_str(), e.name.empty() ? "empty" : "used twice");
      return 2;
    }
    in.estimates.push_back(std::move(e));
  }

  in.gt_file = opt.gt;
  in.gt = kitti::readPoses(opt.gt);
  if (in.gt.empty()) throwFileError(opt.gt, 0, "no poses");
  in.config.rpe_delta_m = opt.rpe_delta_m;
  in.config.with_sim3 = opt.sim3;
  in.config.kitti.lengths_m = opt.lengths_m;
  for (auto& e : in.estimates) e.poses = loadEstimate(e.file, opt.gt, in.gt.size());

  for (auto& e : in.estimates) {
    Stopwatch watch;
    e.metrics = slam::evaluateTrajectory(in.gt, e.poses, in.config);
    spdlog::debug("eval: {} evaluated in {:.1f} ms ({} segments)", e.name, watch.elapsedMs(), e.metrics.kitti.num_segments);
  }

  const double gt_length = in.estimates.front().metrics.gt_length_m;
  if (in.estimates.front().metrics.kitti.num_segments == 0)
    spdlog::warn("eval: the ground truth is {:.1f} m long, shorter than the shortest segment length ({} m): "
                 "t_err and r_err are n/a (see --lengths)",
                 gt_length, *std::min_element(opt.lengths_m.begin(), opt.lengths_m.end()));
  if (in.estimates.front().metrics.rpe_delta.num_pairs == 0)
    spdlog::warn("eval: the ground truth is {:.1f} m long, shorter than --rpe-delta {} m: RPEd is n/a", gt_length,
                 opt.rpe_delta_m);

  if (!opt.plot_dir.empty())
    for (const std::string& path : writeEvalPlots(opt.plot_dir, in)) spdlog::info("eval: wrote {}", path);

  if (opt.json)
    std::cout << evalJson(in).dump(2) << '\n';
  else
    std::cout << formatEvalTable(in);
  std::cout.flush();
  return 0;
}

}  // namespace

Command addEvalCommand(CLI::App& root) {
  auto opt = std::make_shared<EvalOptions>();
  Command c;
  c.cli = root.add_subcommand("eval",
                              "Evaluate trajectories against ground truth: KITTI devkit metric (t_err %, r_err "
                              "deg/100m over 100..800 m segments), RPE and ATE");
  c.cli->add_option("--gt", opt->gt, "Ground-truth poses (KITTI poses/XX.txt: 12 numbers per line, T_world_cam0)")
      ->required();
  c.cli->add_option("--est", opt->estimates,
                    "Estimated poses, same format and frame count as --gt; NAME=FILE names the row "
                    "(default: the file stem). Repeat to compare several estimates")
      ->required()
      ->take_all();
  c.cli->add_flag("--json", opt->json, "Print one JSON object instead of the table: {ground_truth, config, estimates: {NAME: {t_err_percent, "
                    "r_err_deg_per_100m, num_segments, rpe_frame_*, rpe_delta_*, ate_*, per_length}}}; NaN -> null");
  c.cli->add_option("--plot", opt->plot_dir,
                    "Write trajectories.png, translation_error.png and rotation_error.png into this directory");
  c.cli->add_option("--rpe-delta", opt->rpe_delta_m, "Path distance of the distance-based RPE, metres")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c.cli->add_option("--lengths", opt->lengths_m,
                    "Segment lengths of the KITTI metric, metres, comma separated (the benchmark uses "
                    "100..800; shorter ones suit short sequences)")
      ->delimiter(',')
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c.cli->add_flag("--sim3", opt->sim3, "Also report ATE after Sim(3) (scale-aware) Umeyama alignment, and the scale");
  c.run = [opt] { return runEval(*opt); };
  return c;
}

}  // namespace riw::app
