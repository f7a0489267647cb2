// Trials that flung the needle across the room before issue 29, replayed through the runner on
// today's physics (same experiment files, conditions and trials, so the same seeds). On
// git f545d96 (contacts critically damped, implicit integrator) each ended I with the needle
// metres from the goal: physical_snap condition 2 trial 4 at 22 m/s, 2.56 m away (the giving
// jaws opened on a needle bent between two off-centre grasps); Table III at 1 mm, trial 8, and
// the depth surface's condition 4 trial 28, 2.6 m and 0.55 m away. Each must now keep the needle
// under 2 m/s and within the 10 cm the issue names, whatever the verdict.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "description/config.hpp"
#include "runner/batch.hpp"
#include "runner/trial.hpp"
#include "sim/grip.hpp"

namespace needlebench::runner {
namespace {

std::string sourceDir() {
  const char* env = std::getenv("NB_SOURCE_DIR");
  return env ? env : NB_SOURCE_DIR;
}

struct Flung {
  const char* file;
  int condition;
  int trial;
};

TEST(Ejection, TrialsThatFlungTheNeedleMetresKeepItInTheWorkspace) {
  for (const Flung& f : {Flung{"physical_snap.yaml", 2, 4}, Flung{"exp3_position_noise.yaml", 0, 8},
                         Flung{"surface_perturbation_depth.yaml", 4, 28}}) {
    const description::ExperimentConfig config =
        description::loadExperiment(sourceDir() + "/experiments/" + f.file);
    PhysicsTrialRunner runner;
    double fastest = 0.0;
    TrialObserver observer;
    observer.on_step = [&](const sim::World& w) {
      fastest = std::max(fastest, sim::needleSpeed(w));
    };
    TrialTrace trace;
    const TrialRecord r =
        runner.runTraced(config.conditions[static_cast<std::size_t>(f.condition)], f.trial,
                         seedOf(config, f.condition, f.trial), &trace, &observer);
    std::printf("%s condition %d trial %d: %c (%s), fastest %.3f m/s, %.1f mm from the goal\n",
                f.file, f.condition, f.trial, outcomeCode(r.outcome), r.detail.c_str(), fastest,
                1e3 * r.final_position_error);
    EXPECT_LT(fastest, 2.0) << f.file;
    EXPECT_LT(r.final_position_error, 0.1) << f.file;
    for (const auto& release : r.releases) EXPECT_LT(release.displacement, 0.1) << f.file;
  }
}

}  // namespace
}  // namespace needlebench::runner
