// riwslam: visual-LiDAR SLAM that removes moving objects. Exit codes: 0 success,
// 1 runtime error (bad input included), 2 usage error, 130 stopped by SIGINT/SIGTERM.
#include <riw/core/error.hpp>
#include <riw/core/interrupt.hpp>
#include <riw/core/log.hpp>

#include <cstdio>
#include <exception>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App root{"riwslam: DV-LOAM-style visual-LiDAR SLAM with moving-object removal"};
  root.require_subcommand(1, 1);
  std::string log_level = "info";
  root.add_option("--log-level", log_level, "trace|debug|info|warn|error|off")->capture_default_str();
  root.set_version_flag("--version", "riwslam 0.1.0");
  std::vector<riw::app::Command> commands = riw::app::addAllCommands(root);
  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = root.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    riw::configureLogging(log_level);
    for (auto& c : commands)
      if (c.cli->parsed()) return c.run();
  } catch (const riw::app::Interrupted& e) {
    std::fprintf(stderr, "interrupted: %s\n", e.what());
    return riw::kInterruptedExitCode;
  } catch (const riw::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 2;
}
