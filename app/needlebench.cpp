// The needlebench binary: builds the executor registry (app/registry.hpp: the built-ins, the
// example executors, Python executors when built with Python) and hands it to the command line
// (src/cli).
#include "cli/commands.hpp"
#include "registry.hpp"

int main(int argc, char** argv) {
  const needlebench::execution::ExecutorRegistry registry = needlebench::app::makeRegistry();
  return needlebench::cli::main(argc, argv, registry);
}
