// Each subcommand of the needlebench CLI registers itself on the app. The CLI only parses
// arguments and calls the library.
#pragma once

#include <stdexcept>

#include <CLI/CLI.hpp>

#include "execution/registry.hpp"

namespace needlebench::cli {

// A run stopped by Ctrl-C (or SIGTERM): main exits with 130, the shell's code for SIGINT.
struct Interrupted : std::runtime_error {
  Interrupted() : std::runtime_error("interrupted") {}
};

// The commands that read experiment files take the executor registry that names the executor
// types; it must outlive the app.
void addModelCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addRunCommand(CLI::App& app, const execution::ExecutorRegistry& registry);
void addMergeCommand(CLI::App& app, const execution::ExecutorRegistry& registry);
void addTrialCommand(CLI::App& app, const execution::ExecutorRegistry& registry);
void addPlanCommand(CLI::App& app, const execution::ExecutorRegistry& registry);
void addBenchCommand(CLI::App& app, const execution::ExecutorRegistry& registry);
void addResultsCommands(CLI::App& app, const execution::ExecutorRegistry& registry);
void addSchemaCommand(CLI::App& app, const execution::ExecutorRegistry& registry);

// The whole command line: parses argv, runs the subcommand and returns the exit status (2 for
// bad input, with one line on stderr; 130 when interrupted; 1 for other errors).
int main(int argc, char** argv, const execution::ExecutorRegistry& registry);

}  // namespace needlebench::cli
