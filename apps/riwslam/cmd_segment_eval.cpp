// riwslam segment-eval: scores a RiWNet model as the RiWNet paper's Table 4.
//   riwslam segment-eval --model MODEL.pt|default --data DIR [--subset S ...] [--split test] [--json]
//     per subset (default clear, fog, rain, illumination, all) of a segmentation dataset
//     (synth-dataset output, Virtual KITTI 2, KITTI layout with moving_masks_2): precision,
//     recall, F-measure and mean mask IoU of the true positives. Per frame, predicted and true
//     instances are paired one-to-one by the Hungarian algorithm on mask IoU; a pair with
//     IoU >= 0.5 is a true positive; counts are pooled over frames (riw/segmentation/instance_metrics.hpp).
//     True instances less than --min-height px high (default 25, KITTI's "moderate") are ignored;
//     the figures over every instance come as well ("all_sizes").
//   riwslam segment-eval --model MODEL.pt --kitti SEQ_DIR [--poses P.txt] [--overlay DIR] [--json]
//     real KITTI frames against SemanticKITTI labels projected into image_2
//     (riw/segmentation/kitti_point_metrics.hpp), and the moving-point IoU of the whole scans
//     (the segmenter's point flags, or the points projecting into its masks). A segmenter that
//     uses the neighbour scans (lidar-motion) gets scans t-1 and t+1, with their poses from
//     --poses when given (else it estimates them). Every segmenter gets scan t and the
//     calibration (riwnet cuts its masks to the scan's clusters unless lidar_refine=0).
//     --overlay DIR: DIR/NNNNNN.png per frame, masks tinted, moving points green, static points
//     inside a mask red.
//   riwslam segment-eval --labels DIR --kitti SEQ_DIR [--json]
//     per-point moving labels (SemanticKITTI format, DIR/labels/NNNNNN.label or DIR/NNNNNN.label,
//     e.g. autolabel's) against the sequence's labels: the SemanticKITTI-MOS IoU
//     (riw/segmentation/moving_point_iou.hpp).
// The model runs as the registry's "riwnet" MotionSegmenter; --segmenter NAME [--segmenter-option
// KEY=VALUE ...] scores any other registered segmenter instead (oracle, torchscript, ...).
#include <riw/core/error.hpp>
#include <riw/core/text_table.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/segmentation/moving_point_iou.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "segment_eval.hpp"
#include "segmenters.hpp"

namespace riw::app {

namespace {

struct SegmentEvalOptions {
  std::string model;
  std::string segmenter;                       // instead of --model
  std::vector<std::string> segmenter_options;  // KEY=VALUE
  std::string data, kitti;
  std::string labels;  // predicted per-point labels to score against --kitti
  std::string poses;   // --kitti: KITTI poses given to segmenters that use the neighbour scans
  std::string overlay;  // --kitti: a PNG per frame (masks, moving and masked static points)
  std::vector<std::string> subsets;  // empty = kDefaultSubsets
  std::string split = "test";
  int min_height = 25;  // KITTI's moderate difficulty: boxes >= 25 px high
  bool json = false;
};

const std::vector<std::string> kDefaultSubsets = {"clear", "fog", "rain", "illumination", "all"};

/// The scored segmenter: the registry's riwnet with --model, or --segmenter with its options.
std::unique_ptr<MotionSegmenter> makeScoredSegmenter(const SegmentEvalOptions& o) {
  if (!o.model.empty()) return makeSegmenterRegistry().create("riwnet", {{"model", o.model}});
  return makeSegmenterRegistry().create(o.segmenter, parseSegmenterOptions(o.segmenter_options));
}

/// What the report calls the scored segmenter ("model" in the JSON).
std::string scoredName(const SegmentEvalOptions& o) { return o.model.empty() ? o.segmenter : o.model; }

std::vector<std::string> uniqueSubsets(const std::vector<std::string>& asked) {
  std::vector<std::string> out;
  for (const std::string& s : asked.empty() ? kDefaultSubsets : asked)
    if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
  return out;
}

int runDatasetEval(const SegmentEvalOptions& o) {
  const std::vector<std::string> subsets = uniqueSubsets(o.subsets);
  const ScoringInput input = subsetScoringInput(o.data, subsets, o.split);  // data errors before the model loads
  auto segmenter = makeScoredSegmenter(o);
  // Rule 0: the asked minimum height; rule 1: every instance, whatever its size.
  const auto scores = scoreSegmenterUnder(*segmenter, input, {MatchRules{0.5, o.min_height}, MatchRules{0.5, 0}});
  if (o.json) {
    nlohmann::ordered_json j;
    j["model"] = scoredName(o);
    j["subsets"] = nlohmann::ordered_json::object();
    for (size_t g = 0; g < subsets.size(); ++g) {
      const InstanceMetrics& m = scores[0][g];
      const InstanceMetrics& a = scores[1][g];
      j["subsets"][subsets[g]] = {
          {"precision", 100.0 * m.precision()},
          {"recall", 100.0 * m.recall()},
          {"f_measure", 100.0 * m.fMeasure()},
          {"iou", 100.0 * m.meanIou()},
          {"frames", m.frames()},
          {"instances", m.trueInstances()},
          {"min_height", o.min_height},
          {"ignored_instances", m.ignoredTrueInstances()},
          {"ignored_predictions", m.ignoredPredictions()},
          {"all_sizes",
           {{"precision", 100.0 * a.precision()}, {"recall", 100.0 * a.recall()}, {"f_measure", 100.0 * a.fMeasure()},
            {"iou", 100.0 * a.meanIou()}, {"instances", a.trueInstances()}}}};
    }
    std::cout << j.dump(2) << '\n';
  } else {
    std::printf("segment-eval: %s on %s (split %s); one-to-one Hungarian matching on mask IoU, IoU >= 0.5 = true positive; "
                "true instances under %d px high ignored (\"all sizes\": none ignored)\n",
                scoredName(o).c_str(), o.data.c_str(), o.split.c_str(), o.min_height);
    TextTable table({"subset", "P (%)", "R (%)", "F (%)", "IoU (%)", "frames", "instances", "ignored", "P all (%)",
                     "R all (%)", "F all (%)"});
    table.setFirstColumnWidth(14);
    table.setMinColumnWidth(8);
    for (size_t g = 0; g < subsets.size(); ++g) {
      const InstanceMetrics& m = scores[0][g];
      const InstanceMetrics& a = scores[1][g];
      table.addRow({subsets[g], TextTable::number(100.0 * m.precision(), 2), TextTable::number(100.0 * m.recall(), 2),
                    TextTable::number(100.0 * m.fMeasure(), 2), TextTable::number(100.0 * m.meanIou(), 2),
                    std::to_string(m.frames()), std::to_string(m.trueInstances()),
                    std::to_string(m.ignoredTrueInstances()), TextTable::number(100.0 * a.precision(), 2),
                    TextTable::number(100.0 * a.recall(), 2), TextTable::number(100.0 * a.fMeasure(), 2)});
    }
    std::cout << table.render();
  }
  std::fflush(stdout);
  return 0;
}

int runKittiEval(const SegmentEvalOptions& o) {
  const KittiSequence seq = KittiSequence::open(o.kitti, "", false);
  if (!seq.hasLabels())
    throwFileError(seq.directory() + "/labels", 0, "no SemanticKITTI labels (--kitti needs labels/NNNNNN.label)");
  if (!seq.hasImages()) throwFileError(seq.directory() + "/image_2", 0, "no images (--kitti needs image_2/NNNNNN.png)");
  // For the segmenters that use the neighbour scans.
  const std::vector<SE3> poses_velo = o.poses.empty() ? std::vector<SE3>{} : readVelodynePoses(o.poses, seq);
  auto segmenter = makeScoredSegmenter(o);
  const PointMetricConfig config;
  const KittiScores scores = scoreOnKittiLabels(*segmenter, seq, true, config, poses_velo, o.overlay);
  const PointMetricCounts& c = scores.image;
  const MovingPointCounts& mos = scores.points;
  if (o.json) {
    nlohmann::ordered_json j;
    j["model"] = scoredName(o);
    j["subsets"]["kitti"] = {{"point_precision", 100.0 * c.pointPrecision()},
                             {"point_recall", 100.0 * c.pointRecall()},
                             {"instance_recall", 100.0 * c.instanceRecall()},
                             {"false_instances_per_frame", c.falseInstancesPerFrame()},
                             {"frames", c.frames},
                             {"instances", c.instances},
                             {"moving_iou", 100.0 * mos.iou()},
                             {"moving_true_positives", mos.true_positives},
                             {"moving_false_positives", mos.false_positives},
                             {"moving_false_negatives", mos.false_negatives}};
    std::cout << j.dump(2) << '\n';
  } else {
    std::printf("segment-eval: %s on KITTI %s (%zu frames), SemanticKITTI labels projected into image_2\n",
                scoredName(o).c_str(), seq.directory().c_str(), c.frames);
    std::printf("point precision            %7.2f %%  (%zu of %zu labelled points inside masks are moving)\n",
                100.0 * c.pointPrecision(), c.moving_in_masks, c.labelled_in_masks);
    std::printf("point recall               %7.2f %%  (%zu of %zu moving points inside masks)\n", 100.0 * c.pointRecall(),
                c.moving_in_masks, c.moving_points);
    std::printf("instance recall            %7.2f %%  (%zu of %zu moving instances with >= %zu points, >= %.0f %% in one mask)\n",
                100.0 * c.instanceRecall(), c.instances_found, c.instances, config.min_instance_points,
                100.0 * config.found_fraction);
    std::printf("false instances per frame  %7.2f    (%zu masks with >= %zu static points and no moving one)\n",
                c.falseInstancesPerFrame(), c.false_instances, config.min_false_points);
    std::printf("moving-point IoU (MOS)     %7.2f %%  (whole scans: TP %zu, FP %zu, FN %zu; %s)\n", 100.0 * mos.iou(),
                mos.true_positives, mos.false_positives, mos.false_negatives,
                scores.flagged_frames > 0 ? "the segmenter's own point flags"
                                                   : "points projecting into masks, none outside image_2");
  }
  std::fflush(stdout);
  return 0;
}

int runLabelsEval(const SegmentEvalOptions& o) {
  const KittiSequence seq = KittiSequence::open(o.kitti, "", false);
  if (!seq.hasLabels())
    throwFileError(seq.directory() + "/labels", 0, "no SemanticKITTI labels (--kitti needs labels/NNNNNN.label)");
  const std::string dir = std::filesystem::is_directory(o.labels + "/labels") ? o.labels + "/labels" : o.labels;
  if (!std::filesystem::is_directory(dir)) throwFileError(o.labels, 0, "no such folder of predicted labels");
  MovingPointCounts c;
  for (size_t i = 0; i < seq.size(); ++i) {
    const std::vector<uint32_t> truth = kitti::readLabels(seq.labelPath(i));
    const std::string predicted_path = dir + "/" + kitti::frameName(i) + ".label";
    if (!std::filesystem::exists(predicted_path)) throwFileError(predicted_path, 0, "missing predicted labels of this frame");
    const std::vector<uint32_t> predicted = kitti::readLabels(predicted_path);
    if (predicted.size() != truth.size())
      throwFileError(predicted_path, 0, std::to_string(predicted.size()) + " labels for the " + std::to_string(truth.size()) +
                                            " points of " + seq.labelPath(i));
    c += countMovingPoints(truth, movingFlags(predicted));
  }
  if (o.json) {
    nlohmann::ordered_json j;
    j["model"] = o.labels;
    j["subsets"]["kitti"] = {{"moving_iou", 100.0 * c.iou()},      {"true_positives", c.true_positives},
                             {"false_positives", c.false_positives}, {"false_negatives", c.false_negatives},
                             {"frames", c.frames},                   {"scored_points", c.scored}};
    std::cout << j.dump(2) << '\n';
  } else {
    std::printf("segment-eval: labels %s on KITTI %s (%zu frames), SemanticKITTI-MOS moving-point IoU\n", o.labels.c_str(),
                seq.directory().c_str(), c.frames);
    std::printf("moving IoU  %7.2f %%  (TP %zu, FP %zu, FN %zu of %zu scored points)\n", 100.0 * c.iou(), c.true_positives,
                c.false_positives, c.false_negatives, c.scored);
  }
  std::fflush(stdout);
  return 0;
}

}  // namespace

Command addSegmentEvalCommand(CLI::App& root) {
  auto opt = std::make_shared<SegmentEvalOptions>();
  Command c;
  c.cli = root.add_subcommand("segment-eval",
                              "Score a RiWNet model: P / R / F / mask IoU per weather subset of a segmentation "
                              "dataset (Hungarian matching, IoU >= 0.5), or point metrics on a labelled KITTI sequence");
  auto* model = c.cli->add_option("--model", opt->model, "RiWNet model file, or 'default' for the shipped model");
  auto* segmenter = c.cli->add_option("--segmenter", opt->segmenter,
                                      "Score this registered segmenter instead of a model (oracle, torchscript, ...)");
  auto* segmenter_option = c.cli->add_option("--segmenter-option", opt->segmenter_options,
                                             "KEY=VALUE for --segmenter (repeatable, e.g. model=net.pt)");
  auto* labels = c.cli->add_option("--labels", opt->labels,
                                   "Score per-point moving labels (DIR/labels/NNNNNN.label, SemanticKITTI format) "
                                   "against --kitti's labels: moving-point IoU");
  auto* poses = c.cli->add_option("--poses", opt->poses,
                                  "With --kitti: KITTI poses (camera 0) of the sequence, given to segmenters that use "
                                  "the neighbour scans (lidar-motion) as their initial estimates; without, they "
                                  "estimate the motion themselves");
  auto* overlay = c.cli->add_option("--overlay", opt->overlay,
                                    "With --kitti: write DIR/NNNNNN.png per frame, the masks tinted, moving points "
                                    "green and static points inside a mask red");
  model->excludes(segmenter);
  segmenter_option->needs(segmenter);
  labels->excludes(model);
  labels->excludes(segmenter);
  auto* data = c.cli->add_option("--data", opt->data,
                                 "Segmentation dataset root (synth-dataset output, Virtual KITTI 2, or KITTI sequences "
                                 "with moving_masks_2/)");
  auto* kitti = c.cli->add_option("--kitti", opt->kitti,
                                  "KITTI sequence directory with image_2/, velodyne/, labels/ (SemanticKITTI) and calib.txt");
  auto* subset = c.cli->add_option("--subset", opt->subsets,
                                   "Subset to score (repeatable): clear, fog, rain, illumination, all. Default: all five");
  auto* split = c.cli->add_option("--split", opt->split, "train, test or all")->capture_default_str();
  auto* min_height = c.cli->add_option("--min-height", opt->min_height,
                                       "With --data: true instances whose box is fewer pixels high are ignored (KITTI's "
                                       "moderate difficulty: 25; 0 scores every instance)")
                         ->check(CLI::NonNegativeNumber)
                         ->capture_default_str();
  c.cli->add_flag("--json", opt->json, "Print JSON instead of the table (values in percent)");
  data->excludes(kitti);
  poses->needs(kitti);
  overlay->needs(kitti);
  overlay->excludes(labels);
  poses->excludes(labels);
  subset->needs(data);
  split->needs(data);
  min_height->needs(data);
  c.cli->parse_complete_callback([data, kitti, model, segmenter, labels] {
    if (data->count() == 0 && kitti->count() == 0) throw CLI::RequiredError("--data or --kitti");
    if (labels->count() > 0) {
      if (kitti->count() == 0) throw CLI::RequiredError("--kitti (with --labels)");
      return;
    }
    if (model->count() == 0 && segmenter->count() == 0) throw CLI::RequiredError("--model, --segmenter or --labels");
  });
  c.run = [opt] {
    if (!opt->labels.empty()) return runLabelsEval(*opt);
    return opt->kitti.empty() ? runDatasetEval(*opt) : runKittiEval(*opt);
  };
  return c;
}

}  // namespace riw::app
