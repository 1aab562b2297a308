// riwslam eval: placeholder until the evaluator lands (issue 2).
#include "commands.hpp"

namespace riw::app {
Command addEvalCommand(CLI::App& root) {
  Command c;
  c.cli = root.add_subcommand("eval", "Evaluate trajectories (KITTI devkit metric, RPE, ATE)");
  c.run = [] { return 1; };
  return c;
}
}  // namespace riw::app
