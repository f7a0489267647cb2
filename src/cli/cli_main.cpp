// The command line as a function of the executor registry: the needlebench binary (app/) builds
// the registry and calls it.
#include <cstdio>
#include <exception>

#include "cli/commands.hpp"
#include "util/error.hpp"
#include "util/utf8.hpp"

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
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    // Bad arguments are bad input: one line, exit 2, as for everything else.
    std::fprintf(stderr, "needlebench: %s (needlebench --help)\n", util::oneLine(e.what()).c_str());
    return 2;
  } catch (const Interrupted&) {
    return 130;
  } catch (const util::InputError& e) {
    std::fprintf(stderr, "needlebench: %s\n", util::oneLine(e.what()).c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "needlebench: error: %s\n", util::oneLine(e.what()).c_str());
    return 1;
  }
  return 0;
}

}  // namespace needlebench::cli
