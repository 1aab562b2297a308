#pragma once
// A hand-made segmentation dataset in the `riwslam synth-dataset` layout, small enough for CLI
// tests: one scene "00" of 3 frames (96x64, random images) in the variants clear, fog, rain,
// sunset, morning; frame 0 is train, frames 1 and 2 test. Moving cars: frame 0 one, frame 1 two,
// frame 2 none. So per split test: clear / fog / rain 2 frames and 2 instances each,
// illumination (sunset + morning) 4 and 4, all 10 and 10. The cars' boxes are 15 (frame 0), 20
// and 25 (frame 1) rows high: at segment-eval's default minimum of 25 only one car counts.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace riw::test {

inline const std::vector<std::string>& tinyDatasetVariants() {
  static const std::vector<std::string> v = {"clear", "fog", "rain", "sunset", "morning"};
  return v;
}

/// Frame t's true moving instances.
inline cv::Mat tinyDatasetMask(int t) {
  cv::Mat m = cv::Mat::zeros(64, 96, CV_16UC1);
  if (t == 0) m(cv::Rect(10, 10, 20, 15)).setTo(1);
  if (t == 1) {
    m(cv::Rect(5, 20, 25, 20)).setTo(1);
    m(cv::Rect(50, 15, 30, 25)).setTo(2);
  }
  return m;
}

/// Writes the dataset under `root` (created). with_masks = false leaves moving_masks_2/ out.
inline void writeTinySegmentationDataset(const std::string& root, bool with_masks = true) {
  namespace fs = std::filesystem;
  const std::string seq = root + "/sequences/00";
  fs::create_directories(root + "/subsets");
  fs::create_directories(seq + "/moving_masks_2");
  std::ofstream(root + "/dataset.json") << "{\"format\": \"riwslam synth-dataset 1\"}\n";
  std::ofstream calib(seq + "/calib.txt");
  for (const char* p : {"P0", "P1", "P2", "P3"}) calib << p << ": 100 0 48 0 0 100 32 0 0 0 1 0\n";
  calib << "Tr: 0 -1 0 0 0 0 -1 0 1 0 0 0\n";
  std::ofstream(seq + "/times.txt") << "0.0\n0.1\n0.2\n";
  cv::theRNG().state = 7;
  for (const std::string& v : tinyDatasetVariants()) {
    const std::string dir = seq + (v == "clear" ? "/image_2" : "/image_2_" + v);
    fs::create_directories(dir);
    for (int t = 0; t < 3; ++t) {
      cv::Mat image(64, 96, CV_8UC3);
      cv::randu(image, 0, 255);
      cv::imwrite(dir + "/00000" + std::to_string(t) + ".png", image);
    }
  }
  if (with_masks)
    for (int t = 0; t < 3; ++t) cv::imwrite(seq + "/moving_masks_2/00000" + std::to_string(t) + ".png", tinyDatasetMask(t));
  else
    fs::remove(seq + "/moving_masks_2");
  const std::map<std::string, std::vector<std::string>> subsets = {{"clear", {"clear"}},
                                                                   {"fog", {"fog"}},
                                                                   {"rain", {"rain"}},
                                                                   {"illumination", {"sunset", "morning"}},
                                                                   {"all", tinyDatasetVariants()}};
  for (const auto& [name, variants] : subsets)
    for (const std::string split : {"train", "test"}) {
      std::ofstream list(root + "/subsets/" + name + "_" + split + ".txt");
      for (int t = split == "train" ? 0 : 1; t < (split == "train" ? 1 : 3); ++t)
        for (const std::string& v : variants) list << "00 00000" << t << " " << v << "\n";
    }
}

}  // namespace riw::test
