#include <cstdio>
#include <exception>

#include "cli/commands.hpp"
#include "util/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"needlebench: dual-arm needle handoff testbench (MuJoCo, two dVRK PSMs)"};
  app.require_subcommand(1);
  needlebench::cli::addModelCommand(app);
  needlebench::cli::addRenderCommand(app);
  needlebench::cli::addRunCommand(app);
  needlebench::cli::addMergeCommand(app);
  needlebench::cli::addTrialCommand(app);
  needlebench::cli::addPlanCommand(app);
  needlebench::cli::addBenchCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const needlebench::cli::Interrupted&) {
    return 130;
  } catch (const needlebench::util::InputError& e) {
    std::fprintf(stderr, "needlebench: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "needlebench: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
