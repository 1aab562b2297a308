// Placeholder: replaced by the issue that implements this subcommand.
#include "commands.hpp"

namespace riw::app {
Command addRunCommand(CLI::App& root) {
  Command c;
  c.cli = root.add_subcommand("run", "Run the SLAM pipeline on a sequence (not implemented yet)");
  c.run = [] { return 2; };
  return c;
}
}  // namespace riw::app
