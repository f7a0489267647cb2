// `needlebench check-results` (no committed result older than its physics or its physics code,
// reports/results_check.hpp) and `needlebench fingerprint` (the physics code hash and the
// physics fingerprints of an experiment's conditions, sim/fingerprint.hpp).
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "cli/commands.hpp"
#include "description/config.hpp"
#include "reports/results_check.hpp"
#include "runner/provenance.hpp"
#include "sim/fingerprint.hpp"

namespace needlebench::cli {
namespace {

struct CheckOptions {
  std::string dir = "results";
  std::string root;  // empty: the parent of dir
};

void checkCommand(const CheckOptions& o, const execution::ExecutorRegistry& registry) {
  namespace fs = std::filesystem;
  const fs::path dir(o.dir);
  const fs::path root =
      o.root.empty() ? fs::weakly_canonical(fs::absolute(dir)).parent_path() : fs::path(o.root);
  const auto statuses = reports::checkResults(dir, root, registry);
  int stale = 0;
  int historical = 0;
  int predate = 0;
  for (const auto& s : statuses) {
    const char* word = "fresh";
    if (s.state == reports::ResultStatus::State::kStale) {
      word = "stale";
      ++stale;
    } else if (s.state == reports::ResultStatus::State::kHistorical) {
      word = "historical";
      ++historical;
    } else if (s.state == reports::ResultStatus::State::kPredatesCode) {
      word = "predates";
      ++predate;
    }
    std::printf("%-10s  %s: %s\n", word, s.dir.string().c_str(), s.detail.c_str());
  }
  const int fresh = static_cast<int>(statuses.size()) - stale - historical - predate;
  std::printf("%d fresh, %d historical, %d stale", fresh, historical, stale);
  if (predate > 0) {
    // Written before summaries recorded the code hash: nothing says their code differs.
    std::printf(
        "; %d predate the code fingerprint (scene fingerprint matches; re-run to record "
        "it)",
        predate);
  }
  std::printf("\n");
  std::fflush(stdout);  // the listing before the error line
  if (stale > 0) {
    throw std::runtime_error(std::to_string(stale) + " of " + std::to_string(statuses.size()) +
                             " results are older than this needlebench's physics or physics "
                             "code: re-run them, or keep them as historical records "
                             "(results/README.md)");
  }
}

struct FingerprintOptions {
  std::string file;
  std::vector<std::string> settings;
};

void fingerprintCommand(const FingerprintOptions& o, const execution::ExecutorRegistry& registry) {
  // The code hash is the binary's, the same for every experiment: said once, first.
  std::printf("physics code %s (%d files, listed in cmake/physics_code.cmake)\n",
              sim::physicsCodeHash().c_str(), sim::physicsCodeFiles());
  for (auto& e : description::loadExperimentList(o.file, registry)) {
    for (const auto& s : o.settings) description::applySetting(e, s, registry);
    std::printf("%s  %s\n", runner::experimentFingerprint(e).c_str(), e.name.c_str());
    for (const auto& c : e.conditions) {
      std::printf("  %s  %d %s\n", runner::conditionFingerprint(c).c_str(), c.index,
                  c.label.c_str());
    }
  }
}

}  // namespace

void addResultsCommands(CLI::App& app, const execution::ExecutorRegistry& registry) {
  auto* check = app.add_subcommand(
      "check-results",
      "Check that every summary under DIR carries this binary's physics fingerprint and physics "
      "code hash (exit 1 if not; one written before the code hash passes, counted apart), "
      "unless its README keeps it as a historical record");
  auto c = std::make_shared<CheckOptions>();
  check->add_option("dir", c->dir, "Results directory")->capture_default_str();
  check->add_option("--root", c->root,
                    "Where the summaries' experiment files are relative to (default: DIR/..)");
  check->callback([c, &registry] { checkCommand(*c, registry); });

  auto* fp = app.add_subcommand(
      "fingerprint",
      "Print this binary's physics code hash and the physics fingerprint of each experiment and "
      "condition of FILE");
  auto f = std::make_shared<FingerprintOptions>();
  fp->add_option("file", f->file, "Experiment YAML (or a list file)")->required();
  fp->add_option("--set", f->settings, "SECTION.KEY=VALUE, as for run");
  fp->callback([f, &registry] { fingerprintCommand(*f, registry); });
}

}  // namespace needlebench::cli
