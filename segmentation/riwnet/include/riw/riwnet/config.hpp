#pragma once
// RiWNet's one configuration struct: every part's options with the defaults of the CPU model
// (half-width ResNet-18, RiWFPN with 64 channels, ConvLSTM on P3-P5, light SOLOv2 head, input
// 188x621 = half KITTI resolution). Loaded from YAML (unknown keys and bad values fail naming
// file and line) and written back to YAML inside every model file.
#include <riw/core/config.hpp>
#include <riw/riwnet/backbone.hpp>
#include <riw/riwnet/head.hpp>
#include <riw/riwnet/necks.hpp>
#include <riw/riwnet/postprocess.hpp>

#include <string>
#include <utility>
#include <vector>

namespace riw::riwnet {

struct TemporalConfig {
  bool enabled = true;             // false: single-frame model (frame t+1 is not used)
  std::vector<int> levels{3, 4, 5};  // pyramid levels (2..6) with a ConvLSTM cell (section III-B)
  int64_t kernel = 3;              // ConvLSTM kernel size
};

struct InputConfig {
  int64_t height = 188, width = 621;  // images are resized to this, then padded
  int64_t pad_multiple = 32;          // padded size: a multiple of the coarsest backbone stride
  int64_t paddedHeight() const { return (height + pad_multiple - 1) / pad_multiple * pad_multiple; }
  int64_t paddedWidth() const { return (width + pad_multiple - 1) / pad_multiple * pad_multiple; }
};

struct LossConfig {
  double focal_gamma = 2.0, focal_alpha = 0.25;  // category branch
  double dice_weight = 3.0;                      // mask branch
};

struct RiWNetConfig {
  BackboneConfig backbone;
  NeckConfig neck;
  TemporalConfig temporal;
  std::string head_size = "light";  // light: 2 convs, 256 ch, 128 kernels; full: 4, 512, 256 (SOLOv2 R50)
  HeadConfig head;
  InferenceConfig inference;
  InputConfig input;
  LossConfig loss;

  /// Defaults, with the head's scale ranges scaled to the input size.
  RiWNetConfig();
  /// Reads every section present (errors name `source` and the line) and checks the result.
  static RiWNetConfig fromYaml(ConfigReader& reader);
  static RiWNetConfig fromFile(const std::string& path);
  static RiWNetConfig fromString(const std::string& yaml, const std::string& source);
  /// YAML that fromString reads back to an equal config (scale ranges written out).
  std::string toYaml() const;
  /// Throws riw::Error on inconsistent values (e.g. grids and scale ranges of different lengths).
  void validate() const;
};

/// SOLOv2's light-448 scale ranges (sqrt of box area, input pixels) scaled to an input whose
/// short side is `input_short_side` (the light model trains at short side 448).
std::vector<std::pair<double, double>> scaledScaleRanges(double input_short_side);

/// Sets the light or full head preset (channels, convs, kernel channels); other names fail.
void applyHeadSize(const std::string& size, HeadConfig& head);

}  // namespace riw::riwnet
