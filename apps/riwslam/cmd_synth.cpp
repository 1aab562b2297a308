// Placeholder: replaced by the issue that implements this subcommand.
#include "commands.hpp"

namespace riw::app {
Command addSynthCommand(CLI::App& root) {
  Command c;
  c.cli = root.add_subcommand("synth", "Generate a synthetic KITTI-format sequence (not implemented yet)");
  c.run = [] { return 2; };
  return c;
}
}  // namespace riw::app
