// A needlebench command line of one's own: the built-in executors plus the example's lpc_retry,
// built out of tree against an installed needlebench (find_package(needlebench), see
// CMakeLists.txt). Every subcommand works as in the needlebench binary, e.g.
//   needlebench_examples run lpc_retry.yaml --trials 4 --out out/lpc_retry
#include "cli/commands.hpp"
#include "execution/registry.hpp"
#include "lpc_retry.hpp"

int main(int argc, char** argv) {
  needlebench::execution::ExecutorRegistry registry =
      needlebench::execution::ExecutorRegistry::withBuiltins();
  needlebench::examples::addLpcRetry(registry);
  return needlebench::cli::main(argc, argv, registry);
}
