// One trial of an experiment: the problem from the seed, the plan, its execution in the physics
// with the configured executor, perturbation injector and tracker, and the outcome.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "execution/executor.hpp"
#include "experiment/batch.hpp"
#include "experiment/config.hpp"
#include "motion/scene_validity.hpp"
#include "render/render_rig.hpp"
#include "sim/world.hpp"

namespace needlebench::experiment {

// What a detailed run keeps beyond the record: the event log and the plan.
struct TrialTrace {
  std::vector<execution::Event> events;
  planning::HybridPath plan;
  std::string problem;  // human-readable start and goal
};

// Hook for frame dumps: called with the world after each physics step, and told the index of
// the plan state being worked toward.
struct TrialObserver {
  std::function<void(const sim::World&)> on_step;
  std::function<void(const planning::HybridPath&, const sim::SceneSpec&)> on_plan;
  std::function<void(int state_index, const planning::HybridState& target)> on_segment;
  // Each observation the executor makes through the tracker (e.g. to draw its estimate).
  std::function<void(const execution::NeedleObservation&)> on_observation;
};

sim::SceneSpec sceneSpecFor(const ResolvedCondition& c);
grasp::ClosureSettings closureSettingsFor(const GraspConfig& c);

// What a condition's needle and grasp set make of the world, for planning and simulating: the
// compiled scene, the arms, D_grasp and the planner's validity on that scene.
struct ConditionScene {
  explicit ConditionScene(const ResolvedCondition& c);
  std::shared_ptr<const sim::SceneModel> scene;
  motion::ArmSetup arms;
  grasp::GraspSet grasps;
  std::unique_ptr<motion::SceneValidity> validity;
};
execution::ExecutorParams executorParamsFor(const ExecutorConfig& c);
planning::PlannerConfig plannerConfigFor(const PlannerConfig& c);

// A TrialRunner that simulates: one per worker thread, owning its worlds (one per distinct
// needle model among the conditions it has seen).
class PhysicsTrialRunner : public TrialRunner {
 public:
  PhysicsTrialRunner();
  ~PhysicsTrialRunner() override;
  TrialRecord run(const ResolvedCondition& c, int trial_index, std::uint64_t seed) override;
  TrialRecord runTraced(const ResolvedCondition& c, int trial_index, std::uint64_t seed,
                        TrialTrace* trace, const TrialObserver* observer);

 private:
  struct Setup;
  Setup& setupFor(const ResolvedCondition& c);
  std::vector<std::unique_ptr<Setup>> setups_;
  // The stereo tracker's GL context and renderer, made once per worker (thread) when a
  // condition first asks for it.
  std::shared_ptr<render::RenderRig> render_rig_;
};

}  // namespace needlebench::experiment
