// The executor interface: what carries out a planned regrasp under uncertainty (paper Section
// V). An Executor is handed the plan and an ExecutionContext, the only way it reaches the
// trial's world:
//
//   observes   the tracker's estimate of the needle, the arms' joint readings, the jaws' contact
//              summary, the plan and which of its states it works toward;
//   commands   the two primitives (transfer the held needle to a pose, hand it off to a grasp),
//              joint-space trajectories, or raw joint targets stepped k physics steps, each
//              watched for slip and drop;
//   reports    its decisions to the event log, and an ExecutionStatus with counters at the end.
//
// The trial classifies the outcome (experiment/outcome.hpp), not the executor. An executor
// reports that it ran to its end (kCompleted; the runner then judges the final physics state) or
// that it gave up (kCorrectionFailed, F). The outcomes the physics decides, I, M and D, come
// from the context's own record of the physics events (physicsEvent()), never from what the
// executor returns; the same holds for C++ and Python executors.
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
#include "uncertainty/perturbation.hpp"
#include "util/seed.hpp"
#include "vision/tracker.hpp"

namespace needlebench::vision {
class ToolLocalizer;  // vision/tool_localization.hpp
}  // namespace needlebench::vision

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

struct Event {
  double time = 0;  // s of simulated time
  std::string text;
};

class EventLog {
 public:
  void add(const sim::World& world, std::string text);
  void add(double time, std::string text);  // stamped with `time` (s), e.g. before a reset
  const std::vector<Event>& events() const { return events_; }

 private:
  std::vector<Event> events_;
};

// Injected: the paper's protocol (VI-A), drawn and applied at each release but the plan's last.
// Physical: nothing is injected; the perturbation is whatever the release does to the needle.
enum class PerturbationMode { kInjected, kPhysical };
const char* toString(PerturbationMode mode);

// Draws and applies the needle-pose perturbation when a giving gripper opens (paper VI-A), in
// the spec's hold (uncertainty/perturbation.hpp): with contact, the axis is drawn among those
// the receiving pads hold (uncertainty::heldAxes of motion::padFrame); with attach, among all
// three, and the needle is attached to the receiving jaws until they next open.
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
// The drop window runs on across a re-arm: D is "no arm held the needle for drop_time", however
// the commands and segments that stepped the physics meanwhile were cut. A needle attached to
// the jaws (perturbation.hold: attach) is held by construction (sim::holdsNeedle); the watch,
// armed after the injection, measures its slip against the attached pose.
class HoldWatch {
 public:
  HoldWatch(const grasp::ClosureSettings& closure, const grasp::SlipTolerance& tolerance,
            const grasp::GraspSet& grasps);
  // A new slip reference on `holding_arm`'s grasp as it is now (the drop window is kept).
  void arm(const sim::World& world, int holding_arm);
  // One physics step's check; false once the grasp slipped or the needle dropped.
  bool check(const sim::World& world, int holding_arm);
  // Whether an arm holds the needle now (both blades press with min_normal_force).
  bool held(const sim::World& world) const;
  const grasp::SlipTolerance& tolerance() const { return tolerance_; }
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

// One handoff's closure and release as the context records it, at every handoff that reached
// its closure, whatever ended it: the needle's motion in the receiving jaws during their own
// closure (before the giver opens), and the snap across the release (grasp::AxisSplit).
struct ReleaseRecord {
  int handoff = 0;  // 1-based index in the trial (handoffs whose closure ran)
  int receiving_arm = 0;
  bool injected = false;  // a perturbation was injected at this release
  bool released = false;  // the giving jaws opened (false when the closure missed)
  // How the handoff ended: "" ran to its end, "I" / "D" the hold watch stopped it after the
  // release, "M" the closure missed (no release), "E" a simulation error after the release.
  std::string stopped;
  // The snap: from the closed receiving jaws to the end of the release (or where it stopped).
  grasp::AxisSplit motion;
  // The receiving closure's own re-orientation: from the jaws reaching the grasp to closed, in
  // the receiving jaw frame and in the world (both split on the needle's axes at the grasp).
  grasp::AxisSplit closure;
  grasp::AxisSplit closure_world;
  // The injected perturbation (when injected): drawn axis and what was applied.
  uncertainty::PerturbationAxis axis = uncertainty::PerturbationAxis::kNormal;
  motion::AppliedPerturbation perturbation;
};

// What an executor returns, and what a command tells the executor. An executor returns
// kCompleted or kCorrectionFailed; I, M and D are the statuses commands return when the physics
// watch stopped them (an executor may pass them on, but the trial takes I, M and D from the
// context's record of the physics event alone: ExecutionContext::physicsEvent()).
enum class ExecutionStatus {
  kCompleted,         // the plan ran to its end (the trial then checks the tolerances)
  kCorrectionFailed,  // F; from a command: it could not be planned, nothing moved
  kInsecureGrasp,     // I (from a command: the held grasp slipped; the trial has ended)
  kMissedGrasp,       // M (from a command: the closure found no wire; the giver still holds)
  kDropped,           // D (from a command: no arm held the needle for drop_time; ended)
};
const char* toString(ExecutionStatus status);

// A physics event the context recorded: I (the held grasp slipped beyond the tolerance), D (no
// arm held the needle for drop_time) or M (a closure found no wire between the pads).
struct PhysicsEvent {
  ExecutionStatus status = ExecutionStatus::kDropped;  // kInsecureGrasp, kMissedGrasp, kDropped
  std::string detail;
  double time = 0;  // s of simulated time
};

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

// The trial's side of an execution: everything the context hands out or drives. Built by the
// trial (experiment/trial.cpp) or a test; executors never see it.
struct ExecutionWiring {
  sim::World& world;
  const motion::ArmSetup& setup;
  const grasp::GraspSet& grasps;
  const grasp::ClosureSettings& closure;
  HoldWatch& watch;
  motion::SceneValidity& validity;
  vision::NeedleTracker& tracker;
  PerturbationInjector& perturbation;
  EventLog& log;
  planning::PlannerConfig planner;   // for replanning
  util::Rng* planner_rng = nullptr;  // for replanning (the trial's "planner" stream)
  // Told the index of the plan state each segment works toward (frame dumps, logs).
  std::function<void(int state_index, const planning::HybridState& target)> on_segment;
  // Lost-track handling of every observation (the Gaussian tracker is never lost).
  RetryPolicy tracking_retry{};
  // Told every observation the executor makes (frame dumps draw the estimate).
  std::function<void(const vision::NeedleObservation&)> on_observation;
  // The condition asked for the truth by name (`executor: {privileged: true}`): the context's
  // privileged calls answer instead of throwing PrivilegedAccess.
  bool privileged = false;
  // Tool localization (`tracker: {tools: true}`), or none: at every look both tools are
  // localized in the images, and the context's tool tips and motions go through the corrected
  // kinematics (each arm's base composed with its lumped correction) instead of the nominal.
  vision::ToolLocalizer* tools = nullptr;
  // Told after every tool localization look (the runner's audit of the corrected tools against
  // the truth).
  std::function<void()> on_tool_look = nullptr;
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
// - Commands step the physics. While one runs, the hold watch checks every step the grasp that
//   holds the needle (holdWith sets which arm; a handoff moves it to the receiving arm at the
//   release): a slip or drop stops the command, which returns kInsecureGrasp or kDropped with
//   result.detail set. The context records that event (physicsEvent()) and the trial has ended:
//   every later command moves nothing and returns the same status again. A missed closure
//   returns kMissedGrasp and is recorded too, but the giving arm still holds the needle: the
//   executor may try again, and a later closure that holds clears it. kCorrectionFailed from a
//   command means it could not be planned and nothing moved. Commands add what they did to
//   `result` (handoffs, planning time); the context keeps the release records (releases()).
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
  // The arm the hold watch watches (the one that holds the needle), -1 before holdWith.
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
  // grasps().size(), valid until the next replan or the end of run().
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
  // Arms the hold watch on `arm`, which holds the needle, from its current grasp.
  void holdWith(int arm);
  // Primitive 1: plans a transfer of the needle held by from.arm from the observed pose to `to`
  // (the other arm where it is now) and executes it. kCorrectionFailed when it cannot be
  // planned (result.detail says why). The planning time counts as replanning time.
  ExecutionStatus transfer(const Observation& from, const geometry::Pose& to,
                           ExecutionResult& result);
  // Primitive 2: plans a handoff of the needle from the holding arm to the other arm with grasp
  // index `grasp`, at the observed needle pose, and runs it (closure, release, park).
  // `last_handoff`: no perturbation is injected at its release (the paper's protocol).
  // `last_segment`: nothing follows, so the giving arm stays backed off, open, instead of parking.
  ExecutionStatus handoffTo(int grasp, bool last_handoff, bool last_segment,
                            ExecutionResult& result);
  // A planned handoff to `receiving`. A missed closure returns kMissedGrasp with the giving arm
  // still holding and the receiving jaws closed; a held one releases, perturbs (unless
  // last_handoff), parks the giving arm unless last_segment (with kCheckObservedNeedle: checked
  // against the observed needle and replanned when it would hit it) and records the release.
  ExecutionStatus runHandoff(const motion::HandoffPlan& plan, int receiving, bool last_handoff,
                             bool last_segment, RetreatPolicy retreat, ExecutionResult& result);
  // A joint-space trajectory of one arm (servo with velocity feed-forward, then settle).
  ExecutionStatus follow(const motion::JointTrajectory& trajectory, ExecutionResult& result);
  // Raw control: sets `arm`'s servo target (and, when given, its jaw target) and steps the
  // physics `steps` times, watched like any command.
  ExecutionStatus stepJoints(int arm, const robot::JointVector& q, std::optional<double> jaw,
                             int steps, ExecutionResult& result);
  // I or D (detail set) when the hold watch has stopped a command, kCompleted otherwise.
  ExecutionStatus watchStatus(ExecutionResult& result);
  // The hold watch's rule at this instant, with `arm` as the holding arm: I when its grasp has
  // slipped, D once no arm has held the needle for drop_time (the same window as during a
  // command: a needle let go of for a few milliseconds is not dropped yet, and the next command's
  // watch or the runner's end-of-trial window decides), kCompleted otherwise.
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

  // ---- The runner's record (the trial reads it; executors need not) -------------------------
  // The physics event that decides the trial's I, M or D: the slip or drop that stopped a
  // command, else a missed closure no later closure made good; none otherwise.
  std::optional<PhysicsEvent> physicsEvent() const;
  // Whether a slip or drop has ended the trial (commands then move nothing).
  bool stopped() const { return stop_.has_value(); }
  // Every handoff's closure and release, in order.
  const std::vector<ReleaseRecord>& releases() const { return releases_; }
  // The end-of-trial drop window: while no arm holds the needle, steps the physics with the arms
  // holding their commands, watched, until one holds it again or the watch records D (at most
  // drop_time). Called by the runner when the executor completed.
  void awaitHold();

  // ---- Reports ------------------------------------------------------------------------------
  // A line of the event log, stamped with the simulated time.
  void log(std::string text);

  // ---- Privileged: the simulation's truth (no real robot has it) ----------------------------
  // Whether the condition asked for it (`executor: {privileged: true}`, flagged in the summary).
  bool privileged() const { return wiring_.privileged; }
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
  const motion::ArmSetup& setup() const { return corrected_ ? *corrected_ : wiring_.setup; }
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
  // The release record of handoff `r` (closure held or missed), told how it ended and whether a
  // perturbation was injected at its release.
  void recordRelease(const motion::HandoffResult& r, int receiving, bool injected,
                     std::string stopped, int handoff);
  ExecutionWiring wiring_;
  ExecutorParams params_;
  int target_index_ = -1;
  std::optional<planning::HybridState> target_;
  bool extra_grasp_set_ = false;
  std::optional<PhysicsEvent> stop_;    // I or D: the trial has ended
  std::optional<PhysicsEvent> missed_;  // M: the last closure missed, none held since
  std::vector<ReleaseRecord> releases_;
  int closures_ = 0;  // handoffs that reached their closure
  ReobservePolicy reobserve_;
  ReobserveStats reobserve_stats_;
  std::unique_ptr<vision::VisibilityPredictor> visibility_;  // made at the first re-observation
  std::optional<motion::ArmSetup> corrected_;                // tool localization's corrected arms
};

// Carries out a plan through the context, from the plan's start state (the needle held by
// plan.states.front().arm) toward its goal. Contract:
// - run() returns kCompleted when it got through the plan and the needle should be at the goal;
//   the trial then classifies the final state (S, T or D). kCorrectionFailed says it gave up
//   (F, result.detail says why). The physics decides I, M and D: when the context recorded a
//   physics event (physicsEvent()) the trial takes its class whatever run() returns (kCompleted,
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
