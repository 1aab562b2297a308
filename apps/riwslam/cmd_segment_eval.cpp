// riwslam segment-eval: scores a RiWNet model as the RiWNet paper's Table 4.
//   riwslam segment-eval --model MODEL.pt|default --data DIR [--subset S ...] [--split test] [--json]
//     per subset (default clear, fog, rain, illumination, all) of a segmentation dataset
//     (synth-dataset output, Virtual KITTI 2, KITTI layout with moving_masks_2): precision,
//     recall, F-measure and mean mask IoU of the true positives. Per frame, predicted and true
//     instances are paired one-to-one by the Hungarian algorithm on mask IoU; a pair with
//     IoU >= 0.5 is a true positive; counts are pooled over frames (riw/segmentation/instance_metrics.hpp).
//   riwslam segment-eval --model MODEL.pt --kitti SEQ_DIR [--json]
//     real KITTI frames against SemanticKITTI labels projected into image_2
//     (riw/segmentation/kitti_point_metrics.hpp).
// The model runs as the registry's "riwnet" MotionSegmenter, so any other segmenter plugs in.
#include <riw/core/error.hpp>
#include <riw/datasets/kitti_sequence.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "segment_eval.hpp"
#include "segmenters.hpp"

namespace riw::app {

namespace {

struct SegmentEvalOptions {
  std::string model;
  std::string data, kitti;
  std::vector<std::string> subsets;  // empty = kDefaultSubsets
  std::string split = "test";
  bool json = false;
};

const std::vector<std::string> kDefaultSubsets = {"clear", "fog", "rain", "illumination", "all"};

std::unique_ptr<MotionSegmenter> makeModelSegmenter(const std::string& model) {
  return makeSegmenterRegistry().create("riwnet", {{"model", model}});
}

std::vector<std::string> uniqueSubsets(const std::vector<std::string>& asked) {
  std::vector<std::string> out;
  for (const std::string& s : asked.empty() ? kDefaultSubsets : asked)
    if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
  return out;
}

int runDatasetEval(const SegmentEvalOptions& o) {
  const std::vector<std::string> subsets = uniqueSubsets(o.subsets);
  const ScoringInput input = subsetScoringInput(o.data, subsets, o.split);  // data errors before the model loads
  auto segmenter = makeModelSegmenter(o.model);
  const std::vector<InstanceMetrics> scores = scoreSegmenter(*segmenter, input);
  if (o.json) {
    nlohmann::ordered_json j;
    j["model"] = o.model;
    j["subsets"] = nlohmann::ordered_json::object();
    for (size_t g = 0; g < subsets.size(); ++g) {
      const InstanceMetrics& m = scores[g];
      j["subsets"][subsets[g]] = {{"precision", 100.0 * m.precision()}, {"recall", 100.0 * m.recall()},
                                  {"f_measure", 100.0 * m.fMeasure()},  {"iou", 100.0 * m.meanIou()},
                                  {"frames", m.frames()},               {"instances", m.trueInstances()}};
    }
    std::cout << j.dump(2) << '\n';
  } else {
    std::printf("segment-eval: %s on %s (split %s); one-to-one Hungarian matching on mask IoU, IoU >= 0.5 = true positive\n",
                o.model.c_str(), o.data.c_str(), o.split.c_str());
    std::printf("%-14s %8s %8s %8s %8s %8s %10s\n", "subset", "P (%)", "R (%)", "F (%)", "IoU (%)", "frames", "instances");
    for (size_t g = 0; g < subsets.size(); ++g) {
      const InstanceMetrics& m = scores[g];
      std::printf("%-14s %8.2f %8.2f %8.2f %8.2f %8zu %10zu\n", subsets[g].c_str(), 100.0 * m.precision(),
                  100.0 * m.recall(), 100.0 * m.fMeasure(), 100.0 * m.meanIou(), m.frames(), m.trueInstances());
    }
  }
  std::fflush(stdout);
  return 0;
}

int runKittiEval(const SegmentEvalOptions& o) {
  const KittiSequence seq = KittiSequence::open(o.kitti, "", false);
  if (!seq.hasLabels())
    throwFileError(seq.directory() + "/labels", 0, "no SemanticKITTI labels (--kitti needs labels/NNNNNN.label)");
  if (!seq.hasImages()) throwFileError(seq.directory() + "/image_2", 0, "no images (--kitti needs image_2/NNNNNN.png)");
  auto segmenter = makeModelSegmenter(o.model);
  const PointMetricConfig config;
  const PointMetricCounts c = scoreOnKittiLabels(*segmenter, seq, true, config);
  if (o.json) {
    nlohmann::ordered_json j;
    j["model"] = o.model;
    j["subsets"]["kitti"] = {{"point_precision", 100.0 * c.pointPrecision()},
                             {"point_recall", 100.0 * c.pointRecall()},
                             {"instance_recall", 100.0 * c.instanceRecall()},
                             {"false_instances_per_frame", c.falseInstancesPerFrame()},
                             {"frames", c.frames},
                             {"instances", c.instances}};
    std::cout << j.dump(2) << '\n';
  } else {
    std::printf("segment-eval: %s on KITTI %s (%zu frames), SemanticKITTI labels projected into image_2\n",
                o.model.c_str(), seq.directory().c_str(), c.frames);
    std::printf("point precision            %7.2f %%  (%zu of %zu labelled points inside masks are moving)\n",
                100.0 * c.pointPrecision(), c.moving_in_masks, c.labelled_in_masks);
    std::printf("point recall               %7.2f %%  (%zu of %zu moving points inside masks)\n", 100.0 * c.pointRecall(),
                c.moving_in_masks, c.moving_points);
    std::printf("instance recall            %7.2f %%  (%zu of %zu moving instances with >= %zu points, >= %.0f %% in one mask)\n",
                100.0 * c.instanceRecall(), c.instances_found, c.instances, config.min_instance_points,
                100.0 * config.found_fraction);
    std::printf("false instances per frame  %7.2f    (%zu masks with >= %zu static points and no moving one)\n",
                c.falseInstancesPerFrame(), c.false_instances, config.min_false_points);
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
  c.cli->add_option("--model", opt->model, "RiWNet model file, or 'default' for the shipped model")->required();
  auto* data = c.cli->add_option("--data", opt->data,
                                 "Segmentation dataset root (synth-dataset output, Virtual KITTI 2, or KITTI sequences "
                                 "with moving_masks_2/)");
  auto* kitti = c.cli->add_option("--kitti", opt->kitti,
                                  "KITTI sequence directory with image_2/, velodyne/, labels/ (SemanticKITTI) and calib.txt");
  auto* subset = c.cli->add_option("--subset", opt->subsets,
                                   "Subset to score (repeatable): clear, fog, rain, illumination, all. Default: all five");
  auto* split = c.cli->add_option("--split", opt->split, "train, test or all")->capture_default_str();
  c.cli->add_flag("--json", opt->json, "Print JSON instead of the table (values in percent)");
  data->excludes(kitti);
  subset->needs(data);
  split->needs(data);
  c.cli->parse_complete_callback([data, kitti] {
    if (data->count() == 0 && kitti->count() == 0) throw CLI::RequiredError("--data or --kitti");
  });
  c.run = [opt] { return opt->kitti.empty() ? runDatasetEval(*opt) : runKittiEval(*opt); };
  return c;
}

}  // namespace riw::app
