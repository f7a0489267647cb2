// Each subcommand of the needlebench CLI registers itself on the app. The CLI only parses
// arguments and calls the library.
#pragma once

#include <CLI/CLI.hpp>

namespace needlebench::cli {

void addModelCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addRunCommand(CLI::App& app);
void addTrialCommand(CLI::App& app);
void addPlanCommand(CLI::App& app);
void addBenchCommand(CLI::App& app);

}  // namespace needlebench::cli
