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
  double epsilon_rotation = 0.02;   // rad, likewise
  // SameRS (Algorithm 2): every joint within its own unit's tolerance of the ideal state's.
  double same_rs_rotation = 0.02;    // rad, revolute joints
  double same_rs_insertion = 0.001;  // m, the insertion joint
  double step_length = 0.01;         // m per CorrectTransfer iteration
  double step_rotation = 0.25;       // rad per CorrectTransfer iteration
  int max_iterations = 50;           // CorrectTransfer iterations per call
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

// Injected: the paper's protocol (VI-A), drawn and applied at each release but the plan's last.
// Physical: nothing is injected; the perturbation is whatever the release does to the needle.
enum class PerturbationMode { kInjected, kPhysical };
const char* toString(PerturbationMode mode);

// Draws and applies the needle-pose perturbation when a giving gripper opens (paper VI-A).
class PerturbationInjector {
 public:
  PerturbationInjector(const uncertainty::PerturbationSpec& spec, PerturbationMode mode,
                       util::Rng& rng);
  // Called right after the release at a handoff; never perturbs the plan's last handoff.
  void onRelease(sim::World& world, int holding_arm, const grasp::GraspSet& grasps,
                 double grasp_arc_angle, bool last_handoff, EventLog& log);
  // Whether releases get an injected perturbation (injected mode, enabled).
  bool injects() const { return mode_ == PerturbationMode::kInjected && spec_.enabled; }
  int count() const { return count_; }
  const std::vector<uncertainty::Perturbation>& drawn() const { return drawn_; }
  const std::vector<motion::AppliedPerturbation>& applied() const { return applied_; }

 private:
  uncertainty::PerturbationSpec spec_;
  PerturbationMode mode_;
  util::Rng& rng_;
  int count_ = 0;
  std::vector<uncertainty::Perturbation> drawn_;
  std::vector<motion::AppliedPerturbation> applied_;
};

// Watches the grasp that holds the needle while it moves: its slip in the jaws against the
// reference taken when the watch was armed (or when the holding arm changed), and whether any
// arm still holds the needle. Stops the motion at the first slip or drop.
class HoldWatch {
 public:
  HoldWatch(const grasp::ClosureSettings& closure, const grasp::SlipTolerance& tolerance,
            const grasp::GraspSet& grasps);
  void arm(const sim::World& world, int holding_arm);
  // One physics step's check; false once the grasp slipped or the needle dropped.
  bool check(const sim::World& world, int holding_arm);
  motion::StepMonitor monitor(int holding_arm);
  grasp::HoldVerdict verdict() const { return verdict_; }
  const grasp::Slip& slip() const { return slip_; }
  int holdingArm() const { return reference_.arm; }

 private:
  const grasp::ClosureSettings& closure_;
  grasp::SlipTolerance tolerance_;
  const grasp::GraspSet& grasps_;
  grasp::GraspReference reference_;
  grasp::HoldVerdict verdict_ = grasp::HoldVerdict::kHolding;
  grasp::Slip slip_;
  double unheld_since_ = -1.0;  // s (simulated) when the needle was last held by no arm; -1: held
};

// The needle's motion in the receiving jaws at one release (grasp::AxisSplit), as recorded.
struct ReleaseRecord {
  int handoff = 0;  // 1-based index in the trial
  int receiving_arm = 0;
  bool injected = false;  // a perturbation was injected at this release
  grasp::AxisSplit motion;
};

struct ExecutionContext {
  sim::World& world;
  const motion::ArmSetup& setup;
  const grasp::GraspSet& grasps;
  const grasp::ClosureSettings& closure;
  HoldWatch& watch;
  motion::SceneValidity& validity;
  NeedleTracker& tracker;
  PerturbationInjector& perturbation;
  EventLog& log;
  ExecutorParams params;
  planning::PlannerConfig planner;   // for global replanning
  util::Rng* planner_rng = nullptr;  // for global replanning
  // Told the index of the plan state each segment works toward (frame dumps, logs).
  std::function<void(int state_index, const planning::HybridState& target)> on_segment;
  // Lost-track handling of every observation (the Gaussian tracker is never lost).
  RetryPolicy tracking_retry{};
  // Told every observation the executor makes (frame dumps draw the estimate).
  std::function<void(const NeedleObservation&)> on_observation;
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
  std::vector<ReleaseRecord> releases;
};

class Executor {
 public:
  virtual ~Executor() = default;
  virtual ExecutionResult run(const planning::HybridPath& plan, ExecutionContext& ctx) = 0;
};

std::unique_ptr<Executor> makeExecutor(ExecutorType type);

}  // namespace needlebench::execution
