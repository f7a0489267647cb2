// The referee: the runner's side of a trial's execution, which the method under test can neither
// read nor steer. It watches every physics step of the trial whatever commands cause it
// (primitives, raw joint control, a Python executor, a tracker's waits):
//   - the hold: the slip of the grasp that holds the needle against a reference only it takes
//     (referee/hold_watch.hpp), and whether any arm holds the needle (I and D);
//   - the releases: the giving jaws opening while the receiving ones hold. Every release that is
//     not the plan's final handoff is perturbed (the paper's protocol, VI-A), whether a handoff
//     primitive or raw control made it. The final handoff is the plan's, by count, not the
//     executor's: the plan the trial handed out, or the last plan the trial's planner made for
//     the executor (ExecutionContext::replan) from the state the needle is really in;
//   - missed closures (M), from the handoff primitive's closure report.
// It keeps the record the runner classifies the trial from (physicsEvent(), releases()). Its
// header is not installed and the executor's context hands none of it out
// (execution/executor.hpp): an executor cannot include it, call it or reset it.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "grasp/closure.hpp"
#include "grasp/grasp_set.hpp"
#include "grasp/hold.hpp"
#include "motion/handoff.hpp"
#include "referee/event_log.hpp"
#include "referee/hold_watch.hpp"
#include "referee/injector.hpp"
#include "sim/world.hpp"
#include "uncertainty/perturbation.hpp"

namespace needlebench::referee {

// What the physics decided: I (the held grasp slipped beyond the tolerance), D (no arm held the
// needle for drop_time) or M (a closure found no wire between the pads).
enum class Verdict { kInsecureGrasp, kMissedGrasp, kDropped };

struct PhysicsEvent {
  Verdict verdict = Verdict::kDropped;
  std::string detail;
  double time = 0;  // s of simulated time
};

// One release (or one handoff's closure that missed) as the referee records it: the needle's
// motion in the receiving jaws during their own closure (before the giver opens), and the snap
// across the release (grasp::AxisSplit). A release made by raw control has no closure report:
// its motions are zero.
struct ReleaseRecord {
  int handoff = 0;  // 1-based index in the trial (handoffs whose closure ran, and raw releases)
  int receiving_arm = 0;
  bool injected = false;  // a perturbation was injected at this release
  bool released = false;  // the giving jaws opened (false when the closure missed)
  // How the handoff ended: "" ran to its end, "I" / "D" the hold watch stopped it after the
  // release, "M" the closure missed (no release), "E" a simulation error after the release.
  std::string stopped;
  grasp::AxisSplit motion;  // the snap: from the closed receiving jaws to the end of the release
  // The receiving closure's own re-orientation: from the jaws reaching the grasp to closed, in
  // the receiving jaw frame and in the world (both split on the needle's axes at the grasp).
  grasp::AxisSplit closure;
  grasp::AxisSplit closure_world;
  // The injected perturbation (when injected): drawn axis and what was applied.
  uncertainty::PerturbationAxis axis = uncertainty::PerturbationAxis::kNormal;
  motion::AppliedPerturbation perturbation;
};

class Referee {
 public:
  // `plan_handoffs`: the handoffs of the plan the trial hands the executor (its last is the
  // final one, never perturbed); `start_arm` holds the needle at the start.
  Referee(sim::World& world, const grasp::GraspSet& grasps, const grasp::ClosureSettings& closure,
          const grasp::SlipTolerance& tolerance, PerturbationInjector& injector, EventLog& log,
          int plan_handoffs, int start_arm);

  // ---- Every physics step ------------------------------------------------------------------
  // Called after each physics step of the trial (sim::World's step observer): detects a release
  // that no handoff primitive announced and completes it (perturbation, new hold).
  void afterStep(sim::World& world);
  // One step's check of the hold (a command's monitor); false once it slipped or dropped.
  bool check();
  motion::StepMonitor monitor();

  // ---- The handoff primitive (execution/context.cpp) tells it where it is ------------------
  // The giving jaws are about to open: the watch moves to the receiving arm.
  void giverOpens(int receiving);
  // The giver has let go and backed off: the release is complete (perturbed unless it is the
  // plan's final handoff; the receiving arm's hold begins after the injection).
  void releaseCompleted(int receiving, double grasp_arc_angle);
  // A handoff closure ran: its 1-based index.
  int countClosure() { return ++closures_; }
  int closures() const { return closures_; }
  // A closure missed (M, until a later closure holds) / held.
  void closureMissed(const std::string& detail);
  void closureHeld() { missed_.reset(); }
  // The handoff's record (closure held or missed, and the release if the giver opened).
  // `injected`: a perturbation was injected at its release (injections() grew meanwhile).
  void recordHandoff(const motion::HandoffResult& r, int receiving, bool injected,
                     std::string stopped, int handoff);
  // The trial's planner made the executor a new plan of `handoffs` handoffs from a state with the
  // needle held by `from_arm` at `from_needle`: its last handoff becomes the final one. Ignored
  // (and logged) when that start is not the state the needle is in: another holder, or the
  // needle more than kReplanStartTolerance from where it is (a plan from a made-up state would
  // let an executor choose which release goes unperturbed).
  void planReplaced(int handoffs, int from_arm, const geometry::Pose& from_needle);
  static constexpr double kReplanStartPosition = 0.02;  // m: far beyond any tracker's error
  static constexpr double kReplanStartRotation = 0.5;   // rad: likewise
  // Injections so far (a handoff compares before and after).
  int injections() const { return injector_.count(); }

  // ---- Verdicts -------------------------------------------------------------------------------
  // The arm whose hold is watched (the one that holds the needle).
  int holder() const { return watch_.watchedArm(); }
  // Once the watch stopped a command (slip or drop): the event, recorded once and logged;
  // none while the hold holds.
  std::optional<PhysicsEvent> judge();
  // Whether a slip or drop has ended the trial (commands then move nothing).
  bool stopped() const { return stop_.has_value(); }
  const std::optional<PhysicsEvent>& stop() const { return stop_; }
  // The event that decides the trial's I, M or D: the slip or drop that ended it, else a missed
  // closure no later closure made good; none otherwise.
  std::optional<PhysicsEvent> physicsEvent() const;
  // Every handoff's closure and release, in order.
  const std::vector<ReleaseRecord>& releases() const { return releases_; }
  // Releases completed so far (primitive or raw), and the one that is the plan's final handoff
  // (1-based; never perturbed).
  int releasesCompleted() const { return released_; }
  int finalHandoff() const { return final_handoff_; }
  // The end-of-trial drop window: while no arm holds the needle, steps the physics with the arms
  // holding their commands, watched, until one holds it again or the watch records D (at most
  // drop_time). Called by the runner when the executor completed.
  void awaitHold();
  const HoldWatch& watch() const { return watch_; }
  const PerturbationInjector& injector() const { return injector_; }

 private:
  // Completes a release to `receiving` at arc angle `arc` (rad); returns whether it injected.
  bool completeRelease(int receiving, double arc);

  sim::World& world_;
  const grasp::GraspSet& grasps_;
  PerturbationInjector& injector_;
  EventLog& log_;
  HoldWatch watch_;
  int final_handoff_;                   // 1-based index among all releases of the one not perturbed
  int released_ = 0;                    // releases completed
  int closures_ = 0;                    // handoff closures run (and raw releases)
  bool both_held_ = false;              // both arms held the needle since the last release
  bool primitive_releasing_ = false;    // between giverOpens and releaseCompleted
  bool in_release_ = false;             // re-entrancy guard: an injection may step the world
  std::optional<PhysicsEvent> stop_;    // I or D: the trial has ended
  std::optional<PhysicsEvent> missed_;  // M: the last closure missed, none held since
  std::vector<ReleaseRecord> releases_;
};

}  // namespace needlebench::referee
