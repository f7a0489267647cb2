// A scene, its arms, grasp set and validity, with a helper that finds a valid handoff: the
// common ground of the execution tests.
#pragma once

#include <gtest/gtest.h>

#include <utility>

#include "execution/executor.hpp"
#include "execution/wiring.hpp"
#include "motion/handoff.hpp"
#include "motion/scene_validity.hpp"
#include "planning/planner.hpp"
#include "referee/referee.hpp"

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

  // The needle held at state s (the jaws closed on it through the physics).
  void place(const planning::HybridState& s) {
    std::string why;
    ASSERT_TRUE(motion::placeHeldNeedle(world, setup, grasps, closure, s.arm, grasps[s.grasp],
                                        s.needle, &why))
        << why;
  }
};

// A test's tracker that reports the true needle: it is given the world at construction, as the
// runner gives the Gaussian tracker (a tracker under test sees only the SensorView).
class TruthTracker : public vision::NeedleTracker {
 public:
  explicit TruthTracker(const sim::World& world) : world_(world) {}
  geometry::Pose observe(const vision::SensorView&) override { return world_.needlePose(); }

 protected:
  const sim::World& world_;
};

// The referee of a context on `bench`, wired as a trial wires it: an injector (off unless a spec
// enables it), the event log, and the referee watching `start_arm`'s hold as it is now (place
// the needle first), told of every physics step through the world's step observer.
struct Judge {
  explicit Judge(SceneBench& bench, int start_arm, uncertainty::PerturbationSpec spec = {},
                 grasp::SlipTolerance tolerance = {}, int plan_handoffs = 1,
                 referee::PerturbationMode mode = referee::PerturbationMode::kInjected)
      : b(bench),
        injector(spec, mode, rng),
        referee(bench.world, bench.grasps, bench.closure, tolerance, injector, log, plan_handoffs,
                start_arm) {
    b.world.setStepObserver([this](sim::World& w) { referee.afterStep(w); });
  }
  ~Judge() { b.world.setStepObserver(nullptr); }
  Judge(const Judge&) = delete;
  Judge& operator=(const Judge&) = delete;

  // A context's wiring: no planner generator (replan() says so), no hooks.
  ExecutionWiring wiring(vision::NeedleTracker& tracker) {
    return ExecutionWiring{b.world,   b.setup, b.grasps,
                           b.closure, referee, b.validity,
                           tracker,   log,     planning::PlannerConfig{},
                           nullptr,   {},      {},
                           {}};
  }

  SceneBench& b;
  util::Rng rng{1};
  referee::PerturbationInjector injector;
  referee::EventLog log;
  referee::Referee referee;
};

}  // namespace needlebench::execution
