// The executor's API: what carries out a planned regrasp under uncertainty (paper Section V).
// An Executor is handed the plan and an ExecutionContext, the only way it reaches the trial:
//
//   observes   the tracker's estimate of the needle, the arms' joint readings, the jaws' contact
//              summary, the plan and which of its states it works toward;
//   commands   the two primitives (transfer the held needle to a pose, hand it off to a grasp),
//              joint-space trajectories, or raw joint targets stepped k physics steps;
//   reports    its decisions to the event log, and an ExecutionStatus with counters at the end.
//
// This header is the whole of it. The referee (referee/referee.hpp, not installed) watches every
// physics step whatever command causes it, perturbs every release but the plan's final
// handoff, measures slip against references only it takes, and keeps the record the runner
// classifies the trial from (runner/outcome.hpp). Nothing here returns that record, the
// World, the tracker or the referee; the simulation's truth answers only the privileged calls of
// a condition that asks for them by name (`executor: {privileged: true}`).
// Executors are chosen by name from an ExecutorRegistry (execution/registry.hpp); the built-in
// ones are open loop (Experiment I's control), local path correction (Algorithms 1-3) and
// global replanning (the comparison beyond the paper).
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "execution/reobserve.hpp"
#include "grasp/closure.hpp"
#include "grasp/grasp_set.hpp"
#include "motion/handoff.hpp"
#include "motion/scene_validity.hpp"
#include "planning/hybrid_state.hpp"
#include "planning/planner.hpp"
#include "util/seed.hpp"
#include "vision/tracker.hpp"

namespace needlebench::vision {
class ToolLocalizer;  // vision/tool_localization.hpp
}  // namespace needlebench::vision

namespace needlebench::execution {
struct ExecutionWiring;  // execution/wiring.hpp: the runner's, not installed
}  // namespace needlebench::execution

namespace needlebench::execution {

// The tolerances and step sizes every built-in executor reads (YAML `executor:` keys of the
// same names, execution/registry.hpp). Other executors may read them too.
struct ExecutorParams {
  double epsilon_position = 0.001;  // m: "same needle pose" and the transfer loop's stop
  double epsilon_rotation = 0.02;   // rad, likewise
  // SameRS (Algorithm 2): every joint within its own unit's tolerance of the ideal state's.
  double same_rs_rotation = 0.02;    // rad, revolute joints
  double same_rs_insertion = 0.001;  // m, the insertion joint
  double step_length = 0.01;         // m per CorrectTransfer iteration
  double step_rotation = 0.25;       // rad per CorrectTransfer iteration
  int max_iterations = 50;           // CorrectTransfer iterations per call
};

// What an executor returns, and what a command tells the executor. An executor returns
// kCompleted or kCorrectionFailed; I, M and D are the statuses commands return when the
// referee's watch stopped them (an executor may pass them on, but the trial takes I, M and D
// from the referee's record of the physics alone).
enum class ExecutionStatus {
  kCompleted,         // the plan ran to its end (the trial then checks the tolerances)
  kCorrectionFailed,  // F; from a command: it could not be planned, nothing moved
  kInsecureGrasp,     // I (from a command: the held grasp slipped; the trial has ended)
  kMissedGrasp,       // M (from a command: the closure found no wire; the giver still holds)
  kDropped,           // D (from a command: no arm held the needle for drop_time; ended)
};
const char* toString(ExecutionStatus status);

struct ExecutionResult {
  ExecutionStatus status = ExecutionStatus::kCompleted;
  std::string detail;
  int handoffs = 0;
  int corrections = 0;         // corrective motions executed (LPC steps, replanned handoffs)
  int replans = 0;             // global replanning calls
  double replanning_time = 0;  // s planning during execution: LPC corrections, global replans
};

// What the executor believes about one arm: the tracked needle pose and, from the arm's own
// joint readings, the grasp that pose implies.
struct Observation {
  int arm = 0;
  geometry::Pose needle;        // world_T_needle, the tracker's estimate
  geometry::Pose tip_T_needle;  // the grasp: nominal FK of q, inverted, times the estimate
  robot::JointVector q;         // joint readings
  double confidence = 1.0;      // the tracker's, in [0, 1]
  // The tracker's 1-sigma uncertainty of `needle` (0: it does not say), vision::NeedleObservation.
  double sigma_position = 0.0;  // m
  double sigma_rotation = 0.0;  // rad
  int attempts = 1;             // tracker looks it took (more than one: the track was lost)
};

// What the jaws' pads feel (the force sensing a real gripper would report), per arm. What else
// touches the needle is the simulation's truth, not a sensor's: ExecutionContext::trueContacts.
struct ContactSummary {
  // Both blades press with >= min_normal_force, or the needle is attached to the jaws
  // (perturbation.hold: attach; their pads' contacts are off then, so squeeze reads 0).
  std::array<bool, sim::kArms> holds{};
  std::array<double, sim::kArms> squeeze{};  // N, the smaller blade's total normal force
  std::array<double, sim::kArms> jaw{};      // rad, jaw opening reading
};

// A privileged call (the simulation's truth) by an executor of a condition that did not ask for
// it (`executor: {privileged: true}`). Out of run(), it ends the trial E with this message.
struct PrivilegedAccess : std::logic_error {
  using std::logic_error::logic_error;
};

// What to do when a track is lost: re-observe `retries` more times, `wait_steps` physics steps
// apart (the world keeps stepping in between).
struct RetryPolicy {
  int retries = 3;       // re-observations after the first lost one
  int wait_steps = 100;  // physics steps between observations
};

// How a handoff treats the giving arm's way back to park once it has let go.
enum class RetreatPolicy {
  kAsPlanned,            // the open-loop baseline: the plan, whatever the needle did
  kCheckObservedNeedle,  // checked against the observed needle, replanned if it would hit it
};

// The executor's handle on the trial, and its only one: it holds the trial's wiring privately
// and hands out what a real robot has (tracker observations, joint and jaw readings, the jaws'
// force sensing, its own commands, the plan, the nominal models to plan with). No public member
// returns the World, the tracker or the wiring (tests/execution/firewall_test.cpp checks that at
// compile time); the truth is reachable only through the privileged calls, which throw unless
// the condition asked for them by name. Contract:
// - Observing never changes the simulated needle, but estimateNeedle/observe draw from the
//   tracker's generator (one draw per look), so the number and order of observations is part of
//   a trial's result. A tracker that loses the needle (the stereo one) is asked again after a
//   wait in which the physics steps with the arms holding their commands, as often as the
//   trial's tracker section allows; when every look is lost the observation throws
//   TrackingLost (execution/observation.hpp), which the trial records as F with the reason.
// - Planning calls move nothing; they use the nominal kinematics and the collision checker.
// - Commands step the physics, and the referee watches every step: the grasp that holds the
//   needle (the arm that physically holds it; a release moves the watch to the receiving arm),
//   against the reference the referee took when that hold began. A slip or drop stops the
//   command, which returns kInsecureGrasp or kDropped with result.detail set; the trial has
//   ended, and every later command moves nothing and returns the same status again. A missed
//   closure returns kMissedGrasp and is recorded too, but the giving arm still holds the needle:
//   the executor may try again, and a later closure that holds clears it. Every release but the
//   plan's final handoff is perturbed, whichever command made it. kCorrectionFailed from a
//   command means it could not be planned and nothing moved. Commands add what they did to
//   `result` (handoffs, planning time).
// - A SimulationError (MuJoCo instability) propagates out of run() to the trial, which records E.
// - Single-threaded: one context per trial, used by the thread running that trial.
class ExecutionContext {
 public:
  ExecutionContext(const ExecutionWiring& wiring, const ExecutorParams& params);
  ~ExecutionContext();
  ExecutionContext(const ExecutionContext&) = delete;
  ExecutionContext& operator=(const ExecutionContext&) = delete;

  // ---- What it observes ---------------------------------------------------------------------
  // The tracker's estimate of world_T_needle (a fresh draw per call).
  geometry::Pose estimateNeedle();
  // The estimate, `arm`'s joint readings and the grasp they imply, with `arm` as the holding
  // arm. With `planned_grasp` (the grasp the plan says `arm` holds), the tracker's prior is
  // where that grasp puts the needle from the arm's readings and nominal kinematics.
  Observation observe(int arm, std::optional<int> planned_grasp = std::nullopt);
  robot::JointVector joints(int arm) const;  // joint readings
  double jaw(int arm) const;                 // rad, jaw opening reading
  ContactSummary contacts() const;
  double time() const;  // s of simulated time
  const ExecutorParams& params() const { return params_; }
  const motion::ArmSetup& arms() const;            // nominal bases, kinematics, park, limits
  const grasp::GraspSet& grasps() const;           // D_grasp
  geometry::Pose graspTransform(int grasp) const;  // needle_T_tip of grasp index `grasp`
  // The arm that holds the needle, as the robot knows it from its own commands: the start
  // arm, then each handoff's receiving arm (the arm the referee watches).
  int holdingArm() const;
  // Reports that the executor now works toward plan state `state_index` (frame dumps and the
  // ghost needle show it); target() returns it afterwards.
  void workingToward(int state_index, const planning::HybridState& target);
  int targetIndex() const { return target_index_; }
  const std::optional<planning::HybridState>& target() const { return target_; }

  // ---- Planning (nothing moves) -------------------------------------------------------------
  // A straight-line transfer of the needle held by `arm` (grasp tip_T_needle) from `from` to
  // `to`, starting at joints q_start, collision-checked with the other arm at q_other with its
  // jaw opened jaw_other (rad).
  motion::MotionPlan planTransfer(int arm, const robot::JointVector& q_start,
                                  const geometry::Pose& from, const geometry::Pose& to,
                                  const geometry::Pose& tip_T_needle,
                                  const robot::JointVector& q_other, double jaw_other = 0.0);
  // A handoff to `receiving` (now at q_receiving) of the needle at pose `needle`, held by the
  // other arm at q_giving, taken with grasp needle_T_tip.
  motion::HandoffPlan planHandoff(int receiving, const robot::JointVector& q_receiving,
                                  const robot::JointVector& q_giving, const geometry::Pose& needle,
                                  const geometry::Pose& needle_T_tip);
  // Only the giving arm's release and park (Algorithm 2's GenerateNewReleasePath).
  motion::HandoffPlan planRelease(int giving, const robot::JointVector& q_giving,
                                  const robot::JointVector& q_other, const geometry::Pose& needle);
  // Whether the arms at these joints, jaws and needle pose collide (motion/scene_checker.hpp).
  bool collisionFree(const motion::SceneConfiguration& c);
  // A new hybrid plan from `from` to `goal` with the trial's planner and its generator. With
  // `observed_grasp` (needle_T_tip), `from` may hold the needle with it as grasp index
  // grasps().size(), valid until the next replan or the end of run(). A solved plan whose start
  // is the state the needle is in becomes the plan whose last handoff the referee leaves
  // unperturbed (referee/referee.hpp).
  planning::PlanResult replan(const planning::HybridState& from, const planning::HybridState& goal,
                              const std::optional<geometry::Pose>& observed_grasp);
  // Why a state is invalid for the planner ("" when valid).
  std::string whyInvalid(const planning::HybridState& s) const;
  // A straight joint-space move of `arm` from q_from to q_to, collision-checked against
  // `scene` (the other arm and the needle where it puts them; `arm`'s entry is replaced).
  motion::MotionPlan planJointMove(int arm, const robot::JointVector& q_from,
                                   const robot::JointVector& q_to,
                                   const motion::SceneConfiguration& scene);

  // ---- Commands (the physics moves) ---------------------------------------------------------
  // Says that `arm` holds the needle. The referee watches the arm that physically holds it and
  // takes its own references, so this changes nothing it measures; a claim that disagrees with
  // holdingArm() is logged. Kept so that executors written before the referee compile.
  void holdWith(int arm);
  // Primitive 1: plans a transfer of the needle held by from.arm from the observed pose to `to`
  // (the other arm where it is now) and executes it. kCorrectionFailed when it cannot be
  // planned (result.detail says why). The planning time counts as replanning time.
  ExecutionStatus transfer(const Observation& from, const geometry::Pose& to,
                           ExecutionResult& result);
  // Primitive 2: plans a handoff of the needle from the holding arm to the other arm with grasp
  // index `grasp`, at the observed needle pose, and runs it (closure, release, park).
  // `last_handoff`: the executor's belief that this is the plan's final handoff. The referee
  // decides the injection (every release but the plan's final handoff is perturbed); the flag
  // only logs a disagreement. `last_segment`: nothing follows, so the giving arm stays backed
  // off, open, instead of parking.
  ExecutionStatus handoffTo(int grasp, bool last_handoff, bool last_segment,
                            ExecutionResult& result);
  // A planned handoff to `receiving`. A missed closure returns kMissedGrasp with the giving arm
  // still holding and the receiving jaws closed; a held one releases (the referee perturbs it
  // unless it is the plan's final handoff), parks the giving arm unless last_segment (with
  // kCheckObservedNeedle: checked against the observed needle and replanned when it would hit
  // it).
  ExecutionStatus runHandoff(const motion::HandoffPlan& plan, int receiving, bool last_handoff,
                             bool last_segment, RetreatPolicy retreat, ExecutionResult& result);
  // A joint-space trajectory of one arm (servo with velocity feed-forward, then settle).
  ExecutionStatus follow(const motion::JointTrajectory& trajectory, ExecutionResult& result);
  // Raw control: sets `arm`'s servo target (and, when given, its jaw target) and steps the
  // physics `steps` times, watched like any command: a release made this way is perturbed like a
  // primitive's.
  ExecutionStatus stepJoints(int arm, const robot::JointVector& q, std::optional<double> jaw,
                             int steps, ExecutionResult& result);
  // I or D (detail set) when the hold watch has stopped a command, kCompleted otherwise.
  ExecutionStatus watchStatus(ExecutionResult& result);
  // The referee's rule at this instant, on the hold it watches (`arm` is the executor's claim,
  // as in holdWith): I when that grasp has slipped, D once no arm has held the needle for
  // drop_time (the same window as during a command: a needle let go of for a few milliseconds is
  // not dropped yet, and the next command's watch or the runner's end-of-trial window decides),
  // kCompleted otherwise. It resets nothing.
  ExecutionStatus checkHeld(int arm, ExecutionResult& result);

  // ---- Re-observation (execution/reobserve.hpp) ----------------------------------------------
  // From now on, a look at the needle held by the watched arm whose confidence is below
  // policy.below, or that is lost, first makes up to policy.max re-observation motions (the
  // holding arm turns the needle into view, rankReobserveMotions, planned as a collision-checked
  // transfer and executed like any command) and looks again after each; a look still lost then
  // takes the tracker section's retries. A motion is made only when one gains min_gain of the
  // predicted visible share and is plannable. With policy.go_back the arm then returns to where
  // it was and the observation is the last look's estimate carried back with the jaws (the
  // nominal kinematics), so that the plan's next motion starts where it would have; without, the
  // executor goes on from where the needle went. Off (the default): looks are as before. Throws
  // std::invalid_argument for a policy that does not validate.
  void setReobservation(const ReobservePolicy& policy);
  const ReobservePolicy& reobservation() const { return reobserve_; }
  // What it cost so far (the trial records it).
  const ReobserveStats& reobservations() const { return reobserve_stats_; }

  // Whether a slip or drop has ended the trial (commands then move nothing).
  bool stopped() const;

  // ---- Reports ------------------------------------------------------------------------------
  // A line of the event log, stamped with the simulated time.
  void log(std::string text);

  // ---- Privileged: the simulation's truth (no real robot has it) ----------------------------
  // Whether the condition asked for it (`executor: {privileged: true}`, flagged in the summary).
  bool privileged() const;
  // The true world_T_needle. Throws PrivilegedAccess unless privileged().
  geometry::Pose trueNeedlePose() const;
  // What else touches the needle besides the holding jaws ("" when nothing), e.g. "table".
  // Throws PrivilegedAccess unless privileged().
  std::string trueContacts() const;

 private:
  void requirePrivilege(const char* call) const;
  // `arm`'s tool tip as the robot believes it: joint readings through the nominal kinematics
  // (with tool localization: through the corrected ones, setup()).
  geometry::Pose believedTip(int arm) const;
  // The arms the context plans and moves with: the wiring's nominal setup, or with tool
  // localization its bases corrected at the last look.
  const motion::ArmSetup& setup() const;
  // With tool localization: localizes both tools in the images now and corrects setup().
  // Looks happen at every needle look and, in a handoff, at the pre-grasp (runHandoff), where the
  // receiving instrument is in view next to the needle and its approach is planned again.
  void localizeTools();
  // One observation through the tracker with its re-observations and retries (TrackingLost when
  // all were lost).
  vision::NeedleObservation look(int holding_arm, std::optional<int> planned_grasp, int* attempts);
  // The tracker's hint for a look with `holding_arm` holding (the planned grasp's prior).
  vision::TrackingHint hintFor(int holding_arm, std::optional<int> planned_grasp) const;
  // One re-observation motion of `arm`, which holds the needle the look `seen` reported; false
  // (logged, counted as declined) when no candidate gains enough or none is plannable.
  bool reobserveOnce(int arm, const vision::NeedleObservation& seen);
  // After re-observing: `arm` back to q_back (a transfer of the needle as `seen`, planned and
  // checked like one), and `seen` carried back with the jaws by the nominal kinematics.
  void returnAfterReobserving(int arm, const robot::JointVector& q_back,
                              vision::NeedleObservation& seen);
  // After a slip or drop: the recorded status, the event's detail in result.detail.
  ExecutionStatus refuse(ExecutionResult& result) const;
  std::unique_ptr<ExecutionWiring> wiring_;
  vision::SensorView view_;  // the trial as the tracker and tool localization see it
  ExecutorParams params_;
  int target_index_ = -1;
  std::optional<planning::HybridState> target_;
  bool extra_grasp_set_ = false;
  int holding_ = -1;  // the arm that holds the needle, as the robot's commands tell it
  ReobservePolicy reobserve_;
  ReobserveStats reobserve_stats_;
  std::unique_ptr<vision::VisibilityPredictor> visibility_;  // made at the first re-observation
  std::optional<motion::ArmSetup> corrected_;                // tool localization's corrected arms
};

// Carries out a plan through the context, from the plan's start state (the needle held by
// plan.states.front().arm) toward its goal. Contract:
// - run() returns kCompleted when it got through the plan and the needle should be at the goal;
//   the trial then classifies the final state (S, T or D). kCorrectionFailed says it gave up
//   (F, result.detail says why). The physics decides I, M and D: when the referee recorded a
//   physics event the trial takes its class whatever run() returns (kCompleted,
//   F, or the command's status passed on); a run() that returns kInsecureGrasp, kMissedGrasp or
//   kDropped without such an event is recorded as F ("the executor reported ... without a
//   physics event"). Commands after a slip or drop move nothing, so an executor that carries on
//   changes nothing but its own log.
// - It must be deterministic given the context's observations: randomness only from the
//   generator its factory was given (registry.hpp), never from global state.
// - A new instance runs each trial (registry.hpp): state does not carry over between trials.
class Executor {
 public:
  virtual ~Executor() = default;
  virtual ExecutionResult run(const planning::HybridPath& plan, ExecutionContext& ctx) = 0;
};

}  // namespace needlebench::execution
