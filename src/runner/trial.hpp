// One trial of an experiment: the problem from the seed, the plan, its execution in the physics
// with the configured executor, perturbation injector and tracker, and the outcome.
#pragma once

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "description/config.hpp"
#include "execution/executor.hpp"
#include "execution/registry.hpp"
#include "motion/scene_validity.hpp"
#include "render/render_rig.hpp"
#include "runner/batch.hpp"
#include "runner/tracker_audit.hpp"
#include "sim/world.hpp"
#include "uncertainty/calibration.hpp"
#include "util/error.hpp"

namespace needlebench::referee {  // referee/referee.hpp: the runner's, not installed
class EventLog;
class PerturbationInjector;
class Referee;
}  // namespace needlebench::referee

namespace needlebench::runner {

// What a detailed run keeps beyond the record: the event log and the plan.
struct TrialTrace {
  std::vector<TrialEvent> events;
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
  std::function<void(const vision::NeedleObservation&)> on_observation;
};

sim::SceneSpec sceneSpecFor(const description::ResolvedCondition& c);
grasp::ClosureSettings closureSettingsFor(const description::GraspConfig& c);
// The section's sigmas times its scale.
uncertainty::CalibrationSpec calibrationSpecFor(const description::CalibrationConfig& c);
// A trial's true arms: each arm's calibration and joint-offset error drawn from `rng` (arm 0,
// then arm 1) and set in the world.
void drawTrueArms(sim::World& world, const uncertainty::CalibrationSpec& spec, util::Rng& rng);

// What a condition's needle and grasp set make of the world, for planning and simulating: the
// compiled scene, the arms, D_grasp and the planner's validity on that scene.
struct ConditionScene {
  explicit ConditionScene(const description::ResolvedCondition& c);
  std::shared_ptr<const sim::SceneModel> scene;
  motion::ArmSetup arms;
  grasp::GraspSet grasps;
  std::unique_ptr<motion::SceneValidity> validity;
};
execution::ExecutorParams executorParamsFor(const description::ExecutorConfig& c);

class TrialSession;

// A TrialRunner that simulates: one per worker thread, owning its worlds (one per distinct
// scene and motion among the conditions it has seen, the two most recently used: a grid over
// the physics keeps at most two scenes per worker, ~200 MB each). Executors come from `registry`
// by the condition's executor type; the registry must outlive the runner.
class PhysicsTrialRunner : public TrialRunner {
 public:
  PhysicsTrialRunner();
  explicit PhysicsTrialRunner(const execution::ExecutorRegistry& registry);
  ~PhysicsTrialRunner() override;
  TrialRecord run(const description::ResolvedCondition& c, int trial_index,
                  std::uint64_t seed) override;
  TrialRecord runTraced(const description::ResolvedCondition& c, int trial_index,
                        std::uint64_t seed, TrialTrace* trace, const TrialObserver* observer);
  // A trial set up as run() sets it up (problem, plan, start state), for a caller that drives it
  // itself (the step API). The session uses this runner's world: one at a time per runner, and
  // it must end before the runner is destroyed or starts another.
  std::unique_ptr<TrialSession> start(const description::ResolvedCondition& c, int trial_index,
                                      std::uint64_t seed, const TrialObserver* observer = nullptr);

  // Test-only fault injection: called after every physics step of every trial this runner runs,
  // with the condition's and the trial's index; it may throw or corrupt the world
  // (tests/runner/fault_test.cpp). Nothing in the CLI or the experiment files sets it.
  using FaultHook = std::function<void(int condition, int trial, sim::World& world)>;
  void setFaultHook(FaultHook hook) { fault_hook_ = std::move(hook); }

  // How many condition scenes (world, model, collision twin, validity) the runner holds now:
  // at most 2, the most recently used (tests/runner/scene_cache_test.cpp).
  std::size_t scenesHeld() const { return setups_.size(); }

  struct Setup;

 private:
  Setup& setupFor(const description::ResolvedCondition& c);
  const execution::ExecutorRegistry& registry_;
  std::vector<std::unique_ptr<Setup>> setups_;
  // The stereo tracker's GL context and renderer, made once per worker (thread) when a
  // condition first asks for it.
  std::shared_ptr<render::RenderRig> render_rig_;
  FaultHook fault_hook_;
};

// One trial set up and under way: its seed streams, problem, plan, start state, tracker,
// perturbation injector, hold watch, event log and the executor's context. The outcome is the
// runner's reading of the executor's result and the final physics state (record()).
class TrialSession {
 public:
  ~TrialSession();
  TrialSession(const TrialSession&) = delete;
  TrialSession& operator=(const TrialSession&) = delete;

  // Planned and placed: an executor may run. Otherwise the trial already ended (record() says
  // why: no plan, or a simulation error while placing the start state).
  bool ready() const { return context_ != nullptr; }
  execution::ExecutionContext& context();
  const planning::HybridPath& plan() const { return plan_.path; }
  const planning::RegraspProblem& problem() const { return problem_; }
  const description::ResolvedCondition& condition() const { return condition_; }
  const ConditionScene& scene() const;
  const sim::World& world() const;
  sim::World& world();  // for rendering (mj_forward) only
  // The event log so far: the executor's lines and the referee's (`truth` marks the lines that
  // carry the simulation's truth, for a privileged reader only).
  std::vector<TrialEvent> events() const;
  // The physics event that decides the trial's I, M or D so far (the referee's record): a slip
  // or drop that ended it, else a missed closure no later closure made good.
  struct PhysicsVerdict {
    execution::ExecutionStatus status = execution::ExecutionStatus::kDropped;
    std::string detail;
    double time = 0;  // s of simulated time
  };
  std::optional<PhysicsVerdict> physicsEvent() const;
  // The end-of-trial drop window (referee::Referee::awaitHold): the batch runner gives it to a
  // run that completed before record().
  void awaitHold();
  // The seed of the trial's "executor" stream, the executor's only randomness.
  std::uint64_t executorSeed() const { return executor_seed_; }

  // The runner's classification of the trial as it stands, given what the executor reported:
  // a physics event the context recorded decides I, M or D whatever the executor returned;
  // otherwise kCorrectionFailed is F (and so is an I, M or D the physics never recorded), and
  // kCompleted is judged on the final state (S, T or D; runner/outcome.hpp, classifyRun).
  // It reads the state at this instant: the batch runner first gives a completed run the
  // end-of-trial drop window (ExecutionContext::awaitHold). May be called more than once.
  TrialRecord record(const execution::ExecutionResult& result);
  // The trial ended by a simulation error (E): its kind, DOF and joint, the time before MuJoCo's
  // reset, the event log with MuJoCo's messages, and the releases and perturbations so far.
  // Made once: a later call returns the first record.
  TrialRecord recordError(const util::SimulationError& error);
  TrialRecord recordError(const std::string& what);
  // Fills trace (events, plan, problem).
  void fillTrace(TrialTrace& trace) const;

 private:
  // The context's release records and re-observation counts, into the record.
  void addReleases(TrialRecord& rec) const;
  friend class PhysicsTrialRunner;
  TrialSession(PhysicsTrialRunner::Setup& setup, std::shared_ptr<render::RenderRig>& render_rig,
               const description::ResolvedCondition& c, int trial_index, std::uint64_t seed,
               const TrialObserver* observer, const PhysicsTrialRunner::FaultHook& fault_hook);
  PhysicsTrialRunner::Setup& setup_;
  description::ResolvedCondition condition_;
  std::chrono::steady_clock::time_point t0_;
  TrialRecord base_;  // what the set-up measured (condition, seed, planning time, ...)
  std::optional<TrialRecord> error_record_;  // recordError's, once made
  std::optional<TrialRecord> ended_;         // set when the set-up ended the trial
  util::Rng problem_rng_, planner_rng_, perturbation_rng_, tracker_rng_, calibration_rng_;
  util::Rng tools_rng_;  // tool localization's image noise (tracker.tools)
  std::uint64_t executor_seed_ = 0;
  planning::PlannerConfig planner_;
  planning::PlanResult plan_;
  planning::RegraspProblem problem_;
  grasp::ClosureSettings closure_;
  std::unique_ptr<referee::EventLog> log_;
  std::unique_ptr<referee::PerturbationInjector> injector_;
  std::unique_ptr<vision::NeedleTracker> tracker_;
  std::unique_ptr<AuditedTracker> audited_;       // tracker_ as the executor sees it, audited
  std::unique_ptr<vision::ToolLocalizer> tools_;  // tracker.tools: tool localization, or null
  std::unique_ptr<ToolLookAudit> tool_audit_;     // the runner's audit of tools_, or null
  std::unique_ptr<referee::Referee> referee_;
  std::unique_ptr<execution::ExecutionContext> context_;
};

}  // namespace needlebench::runner
