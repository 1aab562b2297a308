#pragma once
// Helpers shared by the test suites: paths to the real data, temp dirs, running the CLI.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <string>

namespace riw::test {

/// ../shared/data (real KITTI); tests that need it skip when it is absent.
inline std::string sharedData(const std::string& rel = "") {
  return std::string(RIW_SHARED_DATA_DIR) + (rel.empty() ? "" : "/" + rel);
}
inline bool haveSharedData() { return std::filesystem::exists(sharedData("kitti-mini")); }
#define RIW_REQUIRE_SHARED_DATA() \
  if (!::riw::test::haveSharedData()) GTEST_SKIP() << "no ../shared/data"

/// A fresh empty directory under the system temp dir, removed on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};
/// Runs `riwslam ARGS` and captures stdout, stderr and the exit code.
CommandResult runCli(const std::string& args);
/// Runs `riwslam ARGS` in the background, sends it `signal` once `ready(stderr so far)` holds
/// (polled every 20 ms; the signal goes anyway after `timeout_s`), waits for it and captures as
/// runCli. exit_code is the process's exit status, or 128 + the signal when one killed it.
CommandResult runCliAndSignal(const std::string& args, const std::function<bool(const std::string&)>& ready,
                              int signal, double timeout_s = 120);
/// Whole file as a string ("" when missing).
std::string readFile(const std::string& path);
void writeFile(const std::string& path, const std::string& text);

}  // namespace riw::test
