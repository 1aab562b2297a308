#pragma once
// Each subcommand lives in its own cmd_*.cpp and registers itself on the root CLI11 app.
#include <riw/core/error.hpp>

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace riw::app {

/// A registered subcommand: its CLI11 app and what to run once parsing succeeded.
/// run() returns the exit code; riw::Error thrown from it becomes "error: ..." and exit 1.
struct Command {
  CLI::App* cli = nullptr;
  std::function<int()> run;
};

Command addSynthCommand(CLI::App& root);         // cmd_synth.cpp
Command addSynthDatasetCommand(CLI::App& root);  // cmd_synth_dataset.cpp
Command addRunCommand(CLI::App& root);           // cmd_run.cpp
Command addEvalCommand(CLI::App& root);          // cmd_eval.cpp
Command addMapEvalCommand(CLI::App& root);       // cmd_map_eval.cpp
Command addCompareCommand(CLI::App& root);       // cmd_compare.cpp
Command addTrainCommand(CLI::App& root);         // cmd_train.cpp
Command addSegmentEvalCommand(CLI::App& root);   // cmd_segment_eval.cpp
Command addSegmentCommand(CLI::App& root);       // cmd_segment.cpp
Command addScanStatsCommand(CLI::App& root);     // cmd_scan_stats.cpp
Command addAutolabelCommand(CLI::App& root);     // cmd_autolabel.cpp

/// Thrown once SIGINT/SIGTERM stopped a command and what it computed is saved (.partial files);
/// main prints the message and exits with kInterruptedExitCode (130).
struct Interrupted : Error {
  using Error::Error;
};

/// All subcommands, in the order `riwslam --help` lists them.
inline std::vector<Command> addAllCommands(CLI::App& root) {
  return {addSynthCommand(root), addSynthDatasetCommand(root), addRunCommand(root), addEvalCommand(root), addMapEvalCommand(root),
          addCompareCommand(root), addTrainCommand(root),
          addSegmentCommand(root), addSegmentEvalCommand(root), addScanStatsCommand(root),
          addAutolabelCommand(root)};
}

}  // namespace riw::app
