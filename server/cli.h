// The `flexlab` command line: run experiments, linearize, list modes.
#pragma once

namespace flexlab {
/// Parses argv and runs the subcommand; returns the process exit code
/// (0 ok, 1 runtime failure such as divergence, 2 bad arguments or config).
int run_cli(int argc, char** argv);
}  // namespace flexlab
