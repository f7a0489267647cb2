// Each subcommand of the needlebench CLI registers itself on the app. The CLI only parses
// arguments and calls the library.
#pragma once

#include <stdexcept>

#include <CLI/CLI.hpp>

namespace needlebench::cli {

// A run stopped by Ctrl-C (or SIGTERM): main exits with 130, the shell's code for SIGINT.
struct Interrupted : std::runtime_error {
  Interrupted() : std::runtime_error("interrupted") {}
};

void addModelCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addRunCommand(CLI::App& app);
void addMergeCommand(CLI::App& app);
void addTrialCommand(CLI::App& app);
void addPlanCommand(CLI::App& app);
void addBenchCommand(CLI::App& app);

}  // namespace needlebench::cli
