// Executors of a planned regrasp under uncertainty (paper Section V): one interface, three
// implementations — open loop (Experiment I's control), local path correction (Algorithms 1-3)
// and global replanning (the comparison beyond the paper).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "execution/tracker.hpp"
#include "grasp/closure.hpp"
#include "grasp/grasp_set.hpp"
#include "motion/handoff.hpp"
#include "motion/scene_validity.hpp"
#include "planning/hybrid_state.hpp"
#include "planning/planner.hpp"
#include "uncertainty/perturbation.hpp"
#include "util/seed.hpp"

namespace needlebench::execution {

enum class ExecutorType { kOpenLoop, kLocalPathCorrection, kGlobalReplanning };
const char* toString(ExecutorType type);

struct ExecutorParams {
  ExecutorType type = ExecutorType::kLocalPathCorrection;
  double epsilon_position = 0.001;  // m: "same needle pose" and the transfer loop's stop
  double epsilon_rotation = 0.02;   // rad, likewise; also SameRS's joint tolerance (rad, and m/10)
  double step_length = 0.01;        // m per CorrectTransfer iteration
  double step_rotation = 0.25;      // rad per CorrectTransfer iteration
  int max_iterations = 50;          // CorrectTransfer iterations per call
};

struct Event {
  double time = 0;  // s of simulated time
  std::string text;
};

class EventLog {
 public:
  void add(const sim::World& world, std::string text);
  const std::vector<Event>& events() const { return events_; }

 private:
  std::vector<Event> events_;
};

// Draws and applies the needle-pose perturbation when a giving gripper opens (paper VI-A).
class PerturbationInjector {
 public:
  PerturbationInjector(const uncertainty::PerturbationSpec& spec, util::Rng& rng);
  // Called right after the release at a handoff; never perturbs the plan's last handoff.
  void onRelease(sim::World& world, int holding_arm, const grasp::GraspSet& grasps,
                 double grasp_arc_angle, bool last_handoff, EventLog& log);
  int count() const { return count_; }
  const std::vector<uncertainty::Perturbation>& applied() const { return applied_; }

 private:
  uncertainty::PerturbationSpec spec_;
  util::Rng& rng_;
  int count_ = 0;
  std::vector<uncertainty::Perturbation> applied_;
};

struct ExecutionContext {
  sim::World& world;
  const motion::ArmSetup& setup;
  const grasp::GraspSet& grasps;
  const grasp::ClosureThresholds& thresholds;
  motion::SceneValidity& validity;
  NeedleTracker& tracker;
  PerturbationInjector& perturbation;
  EventLog& log;
  ExecutorParams params;
  planning::PlannerConfig planner;   // for global replanning
  util::Rng* planner_rng = nullptr;  // for global replanning
  // Told the index of the plan state each segment works toward (frame dumps, logs).
  std::function<void(int state_index, const planning::HybridState& target)> on_segment;
};

enum class ExecutionStatus {
  kCompleted,         // the plan ran to its end (the trial then checks the tolerances)
  kCorrectionFailed,  // F
  kInsecureGrasp,     // I
  kMissedGrasp,       // M
  kDropped,           // D
};

struct ExecutionResult {
  ExecutionStatus status = ExecutionStatus::kCompleted;
  std::string detail;
  int handoffs = 0;
  int corrections = 0;         // corrective motions executed (LPC steps, replanned handoffs)
  int replans = 0;             // global replanning calls
  double replanning_time = 0;  // s planning during execution: LPC corrections, global replans
};

class Executor {
 public:
  virtual ~Executor() = default;
  virtual ExecutionResult run(const planning::HybridPath& plan, ExecutionContext& ctx) = 0;
};

std::unique_ptr<Executor> makeExecutor(ExecutorType type);

}  // namespace needlebench::execution
