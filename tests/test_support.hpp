#pragma once
// Helpers shared by the test suites: paths to the real data, temp dirs, running the CLI.
#include <gtest/gtest.h>

#include <filesystem>
#include <initializer_list>
#include <functional>
#include <string>

namespace riw::test {

/// ../shared/data (real KITTI).
inline std::string sharedData(const std::string& rel = "") {
  return std::string(RIW_SHARED_DATA_DIR) + (rel.empty() ? "" : "/" + rel);
}
inline bool haveSharedData() { return std::filesystem::exists(sharedData("kitti-mini")); }
/// The first of `rels` (paths under ../shared/data) that does not exist, or "".
inline std::string missingSharedData(std::initializer_list<const char*> rels) {
  for (const char* rel : rels)
    if (!std::filesystem::exists(sharedData(rel))) return rel;
  return "";
}
/// Guard of a real-data test, naming every folder or file it reads under ../shared/data. When
/// one is missing while ../shared/data itself exists (as in CI) the test fails, so a run whose
/// data did not arrive, or arrived in part, is red; without ../shared/data at all (a checkout
/// elsewhere) the test skips.
#define RIW_REQUIRE_DATA(...)                                                                                 \
  do {                                                                                                        \
    const std::string riw_missing_ = ::riw::test::missingSharedData({__VA_ARGS__});                           \
    if (!riw_missing_.empty()) {                                                                              \
      if (std::filesystem::exists(::riw::test::sharedData())) GTEST_FAIL() << "missing " << ::riw::test::sharedData(riw_missing_); \
      GTEST_SKIP() << "no " << ::riw::test::sharedData(riw_missing_);                                         \
    }                                                                                                         \
  } while (0)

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
/// The message of the exception `f` throws ("" when it throws none).
std::string errorOf(const std::function<void()>& f);
/// Whole file as a string ("" when missing).
std::string readFile(const std::string& path);
void writeFile(const std::string& path, const std::string& text);

}  // namespace riw::test
