// The command line as a function of the executor registry: the needlebench binary (app/) builds
// the registry and calls it.
#include <cstdio>
#include <exception>

#include "cli/commands.hpp"
#include "util/error.hpp"

namespace needlebench::cli {

int main(int argc, char** argv, const execution::ExecutorRegistry& registry) {
  CLI::App app{"needlebench: dual-arm needle handoff testbench (MuJoCo, two dVRK PSMs)"};
  app.require_subcommand(1);
  addModelCommand(app);
  addRenderCommand(app);
  addRunCommand(app, registry);
  addMergeCommand(app, registry);
  addTrialCommand(app, registry);
  addPlanCommand(app, registry);
  addBenchCommand(app, registry);
  addResultsCommands(app, registry);
  addSchemaCommand(app, registry);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const Interrupted&) {
    return 130;
  } catch (const util::InputError& e) {
    std::fprintf(stderr, "needlebench: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "needlebench: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace needlebench::cli
