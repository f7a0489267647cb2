// `needlebench bench`: a measurement of this machine, not a test. Physics step rate, trial
// throughput at one and two worker threads, and where a trial's wall time goes.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "benchmarks/figures.hpp"
#include "execution/registry.hpp"

namespace needlebench::benchmarks {

struct TrialBenchOptions {
  double seconds = 3.0;  // wall seconds of the physics step measurement
  std::string file;      // a single experiment, read with the registry's executor types
  int trials = 3;  // per condition, run at jobs=1 and again at jobs=2 (smoke: ~1 min on 2 cores)
  std::vector<std::string> settings;  // --set SECTION.KEY=VALUE
  // An MJCF scene stepped passively in the same run, in alternating chunks, as the yardstick of
  // the held-needle step (issue 29's goal: at most 0.25x a passive step of the 2026-12-23 scene,
  // models/reference/); empty: none.
  std::string reference_scene;
};

// Steps the first condition's scene with the needle held for `seconds`, then runs the
// experiment's trials twice (jobs=1, jobs=2) in a temporary directory; the table goes to `out`.
// util::InputError on bad options or a list file.
BenchFigures benchTrials(const TrialBenchOptions& options,
                         const execution::ExecutorRegistry& registry, std::FILE* out);

}  // namespace needlebench::benchmarks
