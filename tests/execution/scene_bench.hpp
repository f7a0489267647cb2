// A scene, its arms, grasp set and validity, with a helper that finds a valid handoff: the
// common ground of the execution tests.
#pragma once

#include <gtest/gtest.h>

#include <utility>

#include "execution/executor.hpp"
#include "motion/handoff.hpp"
#include "motion/scene_validity.hpp"
#include "planning/planner.hpp"

namespace needlebench::execution {

struct SceneBench {
  SceneBench() = default;
  // The same on another scene (e.g. another background).
  explicit SceneBench(const sim::SceneSpec& spec)
      : scene(std::make_shared<const sim::SceneModel>(spec)) {}

  std::shared_ptr<const sim::SceneModel> scene =
      std::make_shared<const sim::SceneModel>(sim::SceneSpec{});
  motion::ArmSetup setup = motion::makeArmSetup(scene->spec());
  grasp::GraspSet grasps{grasp::GraspSetSpec::paperDefault(), scene->spec().needle.shape,
                         scene->spec().jaw.length};
  motion::SceneValidity validity{scene, setup, grasps, motion::ValidityOptions{}};
  sim::World world{scene};
  grasp::ClosureSettings closure;

  // A valid held state (from the problem generator) and a valid handoff of it to the other arm.
  std::pair<planning::HybridState, planning::HybridState> handoffSituation(std::uint64_t seed) {
    util::Rng r(seed);
    for (int attempt = 0; attempt < 200; ++attempt) {
      const auto p = planning::generateProblem(validity, planning::PlannerConfig{}, r);
      if (!p) continue;
      for (int g = 0; g < grasps.size(); ++g) {
        if (validity.handoffValid(p->start, 1 - p->start.arm, g)) {
          return {p->start, planning::HybridState{p->start.needle, 1 - p->start.arm, g}};
        }
      }
    }
    ADD_FAILURE() << "no handoff situation found";
    return {};
  }

  // A context's wiring on this bench: no planner generator (replan() says so), no hooks.
  ExecutionWiring wiring(HoldWatch& watch, vision::NeedleTracker& tracker,
                         PerturbationInjector& injector, EventLog& log) {
    return ExecutionWiring{world,    setup,   grasps,   closure, watch,
                           validity, tracker, injector, log,     planning::PlannerConfig{},
                           nullptr,  {},      {},       {}};
  }

  // The needle held at state s (the jaws closed on it through the physics).
  void place(const planning::HybridState& s) {
    std::string why;
    ASSERT_TRUE(motion::placeHeldNeedle(world, setup, grasps, closure, s.arm, grasps[s.grasp],
                                        s.needle, &why))
        << why;
  }
};

}  // namespace needlebench::execution
