// Placeholder: replaced by the issue that implements this subcommand.
#include "commands.hpp"

namespace riw::app {
Command addSynthDatasetCommand(CLI::App& root) {
  Command c;
  c.cli = root.add_subcommand("synth-dataset", "Generate the synthetic segmentation dataset (not implemented yet)");
  c.run = [] { return 2; };
  return c;
}
}  // namespace riw::app
