// riwslam segment: runs a RiWNet model on every frame of a sequence and writes what it found.
//   riwslam segment --model MODEL.pt|default --sequence DIR/sequences/XX [--image-variant image_2_fog]
//                   [--network-masks] --out DIR
// With velodyne/, each mask is cut to the scan's clusters, as run and compare use them (the riwnet
// segmenter's lidar_refine); --network-masks (or a sequence without scans) writes the network's.
// Writes, per frame t (paired with t+1, the last frame with t-1):
//   DIR/moving_masks_2/NNNNNN.png  16-bit instance ids, 0 = static (the format of synth's
//                                  moving_masks_2, so `run --segmenter oracle` and
//                                  segment-eval's datasets read it)
//   DIR/overlay/NNNNNN.png         the image with tinted, outlined instances
// Each file is written atomically as its frame finishes, so a run stopped early keeps its frames.
#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/core/progress.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>

#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "mask_overlay.hpp"
#include "segment_eval.hpp"
#include "segmenters.hpp"

namespace riw::app {

namespace {

struct SegmentOptions {
  std::string model, sequence, out;
  std::string image_variant = "image_2";
  bool network_masks = false;
};

int runSegment(const SegmentOptions& o) {
  const KittiSequence seq = KittiSequence::open(o.sequence, "", false);
  SequencePairReader reader(seq, o.image_variant);  // fails naming the folder without images
  auto segmenter = makeSegmenterRegistry().create("riwnet", {{"model", o.model}});
  const bool cut = seq.hasVelodyne() && !o.network_masks;
  FrameContent scan_only;
  scan_only.labels = false;
  const std::string masks_dir = o.out + "/moving_masks_2", overlay_dir = o.out + "/overlay";
  ensureDirectory(masks_dir);
  ensureDirectory(overlay_dir);
  size_t instances = 0;
  Progress progress("segment " + seq.name(), seq.size());
  for (size_t t = 0; t < seq.size(); ++t) {
    const auto [image_t, image_t1] = reader.pair(t);
    SegmentationContext ctx;
    Frame frame;
    if (cut) {
      frame = seq.load(t, scan_only);
      ctx.scan = &frame.scan;
      ctx.calib = &seq.calibration();
    }
    const InstanceMasks masks = segmenter->segment(image_t, image_t1, ctx);
    const cv::Mat ids = masks.ids.empty() ? cv::Mat::zeros(image_t.size(), CV_16UC1) : masks.ids;
    const std::string name = kitti::frameName(t) + ".png";
    writeImageAtomic(masks_dir + "/" + name, ids);
    writeImageAtomic(overlay_dir + "/" + name, renderInstanceOverlay(image_t, ids));
    instances += masks.scores.size();
    progress.tick();
  }
  progress.done();
  std::printf("segment: %zu frames of %s (%s), %zu instances%s -> %s/{moving_masks_2,overlay}\n", seq.size(),
              seq.directory().c_str(), o.image_variant.c_str(), instances, cut ? " cut to the scans" : "", o.out.c_str());
  return 0;
}

}  // namespace

Command addSegmentCommand(CLI::App& root) {
  auto opt = std::make_shared<SegmentOptions>();
  Command c;
  c.cli = root.add_subcommand("segment",
                              "Run a RiWNet model on every frame of a sequence: moving_masks_2 PNGs (16-bit ids) and "
                              "overlays");
  c.cli->add_option("--model", opt->model, "RiWNet model file, or 'default' for the shipped model")->required();
  c.cli->add_option("--sequence", opt->sequence, "KITTI-layout sequence directory (image_2/, calib.txt)")->required();
  c.cli->add_option("--image-variant", opt->image_variant, "Image folder to segment, e.g. image_2_fog")
      ->capture_default_str();
  c.cli->add_flag("--network-masks", opt->network_masks,
                  "Write the network's masks as they are (default with velodyne/: cut to the scan's clusters, as "
                  "run and compare use them)");
  c.cli->add_option("--out", opt->out, "Output directory (gets moving_masks_2/ and overlay/)")->required();
  c.run = [opt] { return runSegment(*opt); };
  return c;
}

}  // namespace riw::app
