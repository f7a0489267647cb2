// ExecutionContext: the executor interface over the trial's wiring.
#include <chrono>
#include <cmath>

#include "execution/executor.hpp"
#include "execution/observation.hpp"
#include "execution/segments.hpp"
#include "execution/wiring.hpp"
#include "sim/grip.hpp"
#include "util/error.hpp"
#include "util/timing.hpp"
#include "vision/tool_localization.hpp"

namespace needlebench::execution {
namespace {

using util::secondsSince;

}  // namespace

ExecutionStatus statusOf(referee::Verdict v) {
  switch (v) {
    case referee::Verdict::kInsecureGrasp:
      return ExecutionStatus::kInsecureGrasp;
    case referee::Verdict::kMissedGrasp:
      return ExecutionStatus::kMissedGrasp;
    case referee::Verdict::kDropped:
      return ExecutionStatus::kDropped;
  }
  return ExecutionStatus::kDropped;
}

const char* toString(ExecutionStatus status) {
  switch (status) {
    case ExecutionStatus::kCompleted:
      return "completed";
    case ExecutionStatus::kCorrectionFailed:
      return "correction_failed";
    case ExecutionStatus::kInsecureGrasp:
      return "insecure_grasp";
    case ExecutionStatus::kMissedGrasp:
      return "missed_grasp";
    case ExecutionStatus::kDropped:
      return "dropped";
  }
  return "correction_failed";
}

ExecutionContext::ExecutionContext(const ExecutionWiring& wiring, const ExecutorParams& params)
    : wiring_(std::make_unique<ExecutionWiring>(wiring)),
      view_(wiring_->world, wiring_->sensors),
      params_(params) {}

ExecutionContext::~ExecutionContext() {
  // An observed grasp given to replan() lives in the validity only while this context does.
  if (extra_grasp_set_) wiring_->validity.setExtraGrasp(std::nullopt);
}

const motion::ArmSetup& ExecutionContext::setup() const {
  return corrected_ ? *corrected_ : wiring_->setup;
}

bool ExecutionContext::privileged() const { return wiring_->privileged; }

bool ExecutionContext::stopped() const { return wiring_->referee.stopped(); }

geometry::Pose ExecutionContext::believedTip(int arm) const {
  return setup().base[static_cast<std::size_t>(arm)] *
         setup().kinematics.forward(wiring_->world.armJoints(arm));
}

void ExecutionContext::localizeTools() {
  if (wiring_->tools == nullptr) return;
  wiring_->tools->localize(view_);
  if (wiring_->on_tool_look) wiring_->on_tool_look();
  if (!corrected_) corrected_ = wiring_->setup;
  std::string line = "tools:";
  for (int arm = 0; arm < sim::kArms; ++arm) {
    const auto a = static_cast<std::size_t>(arm);
    const geometry::Pose correction = wiring_->tools->worldCorrection(arm);
    corrected_->base[a] = correction * wiring_->setup.base[a];
    const vision::ToolEstimate& e = wiring_->tools->estimate(arm);
    const geometry::Pose nominal =
        wiring_->setup.base[a] * wiring_->setup.kinematics.forward(wiring_->world.armJoints(arm));
    const geometry::Pose corrected = correction * nominal;
    line += " PSM" + std::to_string(arm + 1) +
            (e.why.empty() ? format(" %.2f mm (%.0f points, %.2f px)",
                                    1e3 * (corrected.translation() - nominal.translation()).norm(),
                                    e.points, e.rms_px)
                           : " kept (" + e.why + ")");
  }
  log(line);
}

vision::TrackingHint ExecutionContext::hintFor(int holding_arm,
                                               std::optional<int> planned_grasp) const {
  vision::TrackingHint hint;
  if (holding_arm >= 0) {
    const geometry::Pose believed_tip = believedTip(holding_arm);
    if (planned_grasp) {
      hint.prior = believed_tip * wiring_->validity.graspTransform(*planned_grasp).inverse();
    }
    hint.holding_tip = believed_tip;
  }
  hint.holding_arm = holding_arm;
  return hint;
}

vision::NeedleObservation ExecutionContext::look(int holding_arm, std::optional<int> planned_grasp,
                                                 int* attempts) {
  localizeTools();
  vision::TrackingHint hint = hintFor(holding_arm, planned_grasp);
  // While waiting for a lost track the arms hold their last commands.
  const WaitSteps wait = [this](int steps) { wiring_->world.step(steps); };
  RetriedObservation r;
  if (!reobserve_.enabled) {
    r = observeWithRetries(wiring_->tracker, view_, hint, wiring_->tracking_retry, wait,
                           &wiring_->log);
  } else {
    r.observation = wiring_->tracker.track(view_, hint);
    // Re-observation: the holding arm turns the needle into view and the tracker looks again.
    std::optional<robot::JointVector> q_before;  // the holding arm before the first motion
    for (int motions = 0;
         motions < reobserve_.max && holding_arm >= 0 && holding_arm == holdingArm() &&
         !stopped() && (r.observation.lost || r.observation.confidence < reobserve_.below);
         ++motions) {
      log(r.observation.lost ? "re-observe: track lost (" + r.observation.why + ")"
                             : format("re-observe: confidence %.2f below %.2f",
                                      r.observation.confidence, reobserve_.below));
      const robot::JointVector q = joints(holding_arm);
      if (!reobserveOnce(holding_arm, r.observation)) break;
      if (!q_before) q_before = q;
      hint = hintFor(holding_arm, planned_grasp);
      r.observation = wiring_->tracker.track(view_, hint);
      ++r.attempts;
    }
    retryWhileLost(wiring_->tracker, view_, hint, wiring_->tracking_retry, wait, &wiring_->log, r);
    if (q_before && reobserve_.go_back && !r.observation.lost && !stopped()) {
      returnAfterReobserving(holding_arm, *q_before, r.observation);
    }
  }
  if (wiring_->on_observation) wiring_->on_observation(r.observation);
  if (r.observation.lost) {
    const std::string why = lostTrackReason(r);
    log(why);
    throw TrackingLost(why);
  }
  if (attempts != nullptr) *attempts = r.attempts;
  return r.observation;
}

void ExecutionContext::returnAfterReobserving(int arm, const robot::JointVector& q_back,
                                              vision::NeedleObservation& seen) {
  // The needle as seen, rigid in the jaws: where the way back takes it.
  const geometry::Pose tip_T_needle = believedTip(arm).inverse() * seen.needle;
  const geometry::Pose back = setup().base[static_cast<std::size_t>(arm)] *
                              setup().kinematics.forward(q_back) * tip_T_needle;
  const int other = otherArm(arm);
  const motion::MotionPlan plan =
      planTransfer(arm, joints(arm), seen.needle, back, tip_T_needle, joints(other), jaw(other));
  if (!plan.ok()) {
    log("re-observe: no way back (" + plan.detail + "); goes on from here");
    return;
  }
  const double t0 = time();
  ExecutionResult moved;  // a slip or drop is recorded (stop_); the executor's watch reads it
  follow(plan.trajectory, moved);
  reobserve_stats_.time += time() - t0;
  // The look's estimate carried back by the kinematics (what the tracker would predict).
  seen.needle = believedTip(arm) * tip_T_needle;
  log("re-observe: back where it was");
}

void ExecutionContext::setReobservation(const ReobservePolicy& policy) {
  policy.validate();
  reobserve_ = policy;
}

bool ExecutionContext::reobserveOnce(int arm, const vision::NeedleObservation& seen) {
  if (!visibility_) {
    visibility_ = std::make_unique<vision::VisibilityPredictor>(wiring_->world.scene());
  }
  // What the robot has: its readings, the estimate (the best guess when lost) and the nominal
  // cameras and kinematics.
  const vision::ArmReadings readings = vision::readArms(wiring_->world);
  const ReobserveChoice choice =
      rankReobserveMotions(setup(), arm, readings, seen.needle, reobserve_, *visibility_);
  const int other = otherArm(arm);
  const robot::JointVector& q = readings.q[static_cast<std::size_t>(arm)];
  const geometry::Pose tip_T_needle = believedTip(arm).inverse() * seen.needle;
  std::string why = "no motion is predicted to show more of the needle";
  for (const ReobserveCandidate& c : choice.candidates) {
    if (c.share < choice.current_share + reobserve_.min_gain) break;
    const motion::MotionPlan plan = planTransfer(arm, q, seen.needle, c.needle, tip_T_needle,
                                                 readings.q[static_cast<std::size_t>(other)],
                                                 readings.jaw[static_cast<std::size_t>(other)]);
    if (!plan.ok()) {
      why = "no motion that shows more is plannable (" + c.motion + ": " + plan.detail + ")";
      continue;
    }
    log("re-observe: " + c.motion +
        format(", predicted in view %.0f %% -> %.0f %%", 100.0 * choice.current_share,
               100.0 * c.share));
    const double t0 = time();
    ExecutionResult moved;  // a slip or drop is recorded (stop_); the executor's watch reads it
    follow(plan.trajectory, moved);
    ++reobserve_stats_.count;
    reobserve_stats_.time += time() - t0;
    return true;
  }
  ++reobserve_stats_.declined;
  log("re-observe: " + why + format(" (predicted in view %.0f %%)", 100.0 * choice.current_share));
  return false;
}

geometry::Pose ExecutionContext::estimateNeedle() {
  return look(holdingArm(), std::nullopt, nullptr).needle;
}

Observation ExecutionContext::observe(int arm, std::optional<int> planned_grasp) {
  Observation o;
  o.arm = arm;
  const vision::NeedleObservation seen = look(arm, planned_grasp, &o.attempts);
  o.q = wiring_->world.armJoints(arm);
  o.needle = seen.needle;
  o.confidence = seen.confidence;
  o.sigma_position = seen.sigma_position;
  o.sigma_rotation = seen.sigma_rotation;
  o.tip_T_needle = believedTip(arm).inverse() * o.needle;
  return o;
}

robot::JointVector ExecutionContext::joints(int arm) const { return wiring_->world.armJoints(arm); }
double ExecutionContext::jaw(int arm) const { return wiring_->world.jawAngle(arm); }

ContactSummary ExecutionContext::contacts() const {
  ContactSummary c;
  for (int arm = 0; arm < sim::kArms; ++arm) {
    const auto a = static_cast<std::size_t>(arm);
    c.holds[a] = sim::holdsNeedle(wiring_->world, arm, wiring_->closure.min_normal_force);
    c.squeeze[a] = sim::readGrip(wiring_->world, arm).squeeze();
    c.jaw[a] = wiring_->world.jawAngle(arm);
  }
  return c;
}

void ExecutionContext::requirePrivilege(const char* call) const {
  if (!wiring_->privileged) {
    throw PrivilegedAccess(std::string("privileged access: ") + call +
                           " reads the simulation's truth, which a real robot does not have; "
                           "an experiment that means it says so (executor: {privileged: true})");
  }
}

geometry::Pose ExecutionContext::trueNeedlePose() const {
  requirePrivilege("trueNeedlePose");
  return wiring_->world.needlePose();
}

std::string ExecutionContext::trueContacts() const {
  requirePrivilege("trueContacts");
  const ContactSummary c = contacts();
  const int holding = holdingArm() >= 0 ? holdingArm() : (c.holds[1] && !c.holds[0] ? 1 : 0);
  return sim::otherNeedleContacts(wiring_->world, holding);
}

double ExecutionContext::time() const { return wiring_->world.time(); }
const motion::ArmSetup& ExecutionContext::arms() const { return setup(); }
const grasp::GraspSet& ExecutionContext::grasps() const { return wiring_->grasps; }
geometry::Pose ExecutionContext::graspTransform(int grasp) const {
  return wiring_->validity.graspTransform(grasp);
}
int ExecutionContext::holdingArm() const { return wiring_->referee.holder(); }

void ExecutionContext::workingToward(int state_index, const planning::HybridState& target) {
  target_index_ = state_index;
  target_ = target;
  if (wiring_->on_segment) wiring_->on_segment(state_index, target);
}

motion::MotionPlan ExecutionContext::planTransfer(int arm, const robot::JointVector& q_start,
                                                  const geometry::Pose& from,
                                                  const geometry::Pose& to,
                                                  const geometry::Pose& tip_T_needle,
                                                  const robot::JointVector& q_other,
                                                  double jaw_other) {
  motion::CheckContext check;
  check.checker = &wiring_->validity.checker();
  check.scene.q[static_cast<std::size_t>(otherArm(arm))] = q_other;
  check.scene.jaw[static_cast<std::size_t>(otherArm(arm))] = jaw_other;
  check.scene.touch[static_cast<std::size_t>(arm)] = motion::NeedleTouch::kHand;
  check.needle_follows_frame = true;
  return motion::planCartesian(setup(), arm, q_start, from, to, tip_T_needle, check);
}

motion::HandoffPlan ExecutionContext::planHandoff(int receiving,
                                                  const robot::JointVector& q_receiving,
                                                  const robot::JointVector& q_giving,
                                                  const geometry::Pose& needle,
                                                  const geometry::Pose& needle_T_tip) {
  return motion::planHandoff(setup(), receiving, q_receiving, q_giving, needle, needle_T_tip,
                             &wiring_->validity.checker());
}

motion::HandoffPlan ExecutionContext::planRelease(int giving, const robot::JointVector& q_giving,
                                                  const robot::JointVector& q_other,
                                                  const geometry::Pose& needle) {
  return motion::planRelease(setup(), giving, q_giving, q_other, needle,
                             &wiring_->validity.checker());
}

bool ExecutionContext::collisionFree(const motion::SceneConfiguration& c) {
  return wiring_->validity.checker().collisionFree(c);
}

planning::PlanResult ExecutionContext::replan(const planning::HybridState& from,
                                              const planning::HybridState& goal,
                                              const std::optional<geometry::Pose>& observed_grasp) {
  wiring_->validity.setExtraGrasp(observed_grasp);
  extra_grasp_set_ = extra_grasp_set_ || observed_grasp.has_value();
  if (wiring_->planner_rng == nullptr) {
    planning::PlanResult none;
    none.failure = "no planner generator in this context";
    return none;
  }
  planning::PlanResult planned =
      planning::planRegrasp(from, goal, wiring_->validity, wiring_->planner, *wiring_->planner_rng);
  // The referee takes the new plan's last handoff for the final one (if it starts where the
  // needle is).
  if (planned.solved) wiring_->referee.planReplaced(planned.path.handoffs(), from.arm, from.needle);
  return planned;
}

std::string ExecutionContext::whyInvalid(const planning::HybridState& s) const {
  return wiring_->validity.whyInvalid(s);
}

motion::MotionPlan ExecutionContext::planJointMove(int arm, const robot::JointVector& q_from,
                                                   const robot::JointVector& q_to,
                                                   const motion::SceneConfiguration& scene) {
  motion::CheckContext check;
  check.checker = &wiring_->validity.checker();
  check.scene = scene;
  return motion::planJointMove(setup(), arm, q_from, q_to, check);
}

void ExecutionContext::holdWith(int arm) {
  if (arm != holdingArm()) {
    log("holdWith PSM" + std::to_string(arm + 1) + ": the referee watches PSM" +
        std::to_string(holdingArm() + 1) + ", which holds the needle");
  }
}

ExecutionStatus ExecutionContext::transfer(const Observation& from, const geometry::Pose& to,
                                           ExecutionResult& result) {
  if (stopped()) return refuse(result);
  holdWith(from.arm);
  const auto t0 = std::chrono::steady_clock::now();
  const motion::MotionPlan plan = planTransfer(from.arm, from.q, from.needle, to, from.tip_T_needle,
                                               joints(otherArm(from.arm)), jaw(otherArm(from.arm)));
  result.replanning_time += secondsSince(t0);
  if (!plan.ok()) {
    result.detail = "transfer not plannable: " + plan.detail;
    return ExecutionStatus::kCorrectionFailed;
  }
  return follow(plan.trajectory, result);
}

ExecutionStatus ExecutionContext::handoffTo(int grasp, bool last_handoff, bool last_segment,
                                            ExecutionResult& result) {
  if (stopped()) return refuse(result);
  if (grasp < 0 || grasp >= wiring_->validity.graspCount()) {
    result.detail = "handoff: no grasp " + std::to_string(grasp);
    return ExecutionStatus::kCorrectionFailed;
  }
  const int giving = holdingArm() >= 0 ? holdingArm() : 0;
  const int receiving = otherArm(giving);
  const Observation obs = observe(giving);
  const auto t0 = std::chrono::steady_clock::now();
  const motion::HandoffPlan plan =
      planHandoff(receiving, joints(receiving), obs.q, obs.needle, graspTransform(grasp));
  result.replanning_time += secondsSince(t0);
  if (!plan.ok()) {
    result.detail = "handoff not plannable: " + plan.detail;
    return ExecutionStatus::kCorrectionFailed;
  }
  return runHandoff(plan, receiving, last_handoff, last_segment,
                    RetreatPolicy::kCheckObservedNeedle, result);
}

ExecutionStatus ExecutionContext::runHandoff(const motion::HandoffPlan& plan, int receiving,
                                             bool last_handoff, bool last_segment,
                                             RetreatPolicy retreat, ExecutionResult& result) {
  if (stopped()) return refuse(result);
  referee::Referee& ref = wiring_->referee;
  const int giving = otherArm(receiving);
  holdWith(giving);  // only logs a disagreement: the referee watches the holder
  // Whether this handoff's release got an injected perturbation: the referee injected one since
  // it began (a handoff stopped between the giver's opening and the injection got none).
  const int injected_before = ref.injections();
  auto injected = [&] { return ref.injections() > injected_before; };
  motion::HandoffHooks hooks;
  hooks.park_giver = !last_segment;
  hooks.monitor = [&ref](const sim::World&, int) { return ref.check(); };
  hooks.before_giver_opens = [&](const sim::World&) {
    // The tracker learns of the handoff as the robot knows it, both tips from the readings, as
    // the giving jaws open: after the retreat the giving tip is no longer where it held the
    // needle (told then, a fused tracker's estimate moved by the retreat, ~10 mm).
    vision::HandoffNotice notice;
    notice.giving = giving;
    notice.receiving = receiving;
    notice.giving_tip = believedTip(giving);
    notice.receiving_tip = believedTip(receiving);
    wiring_->tracker.handedOff(notice);
    ref.giverOpens(receiving);
  };
  hooks.after_release = [&](sim::World&, const grasp::ClosureReport& closure) {
    const bool final_by_count = ref.releasesCompleted() + 1 == ref.finalHandoff();
    if (last_handoff != final_by_count) {
      log(std::string("handoff: the executor ") + (last_handoff ? "took" : "did not take") +
          " this for the plan's final handoff; the referee decides the perturbation");
    }
    ref.releaseCompleted(receiving, closure.arc_angle);
  };
  if (wiring_->tools != nullptr) {
    hooks.at_pregrasp = [&](sim::World&, motion::HandoffPlan& p) {
      // The receiving jaws wait beside the needle, in view: localized there, they approach through
      // the correction measured where the grasp is (the joint offsets make the lumped correction
      // depend on the configuration; the arm may also have been out of view at the last look).
      localizeTools();
      std::string why;
      if (!motion::replanApproach(setup(), receiving, joints(receiving), joints(giving),
                                  &wiring_->validity.checker(), p, &why)) {
        log("approach kept as planned: " + why);
      }
    };
  }
  if (retreat == RetreatPolicy::kCheckObservedNeedle) {
    hooks.before_park = [&](sim::World&, motion::HandoffPlan& p) { recheckPark(*this, giving, p); };
  }
  motion::HandoffResult r;
  try {
    motion::runHandoff(wiring_->world, setup(), plan, receiving, wiring_->grasps, wiring_->closure,
                       hooks, r);
  } catch (const util::SimulationError&) {
    // The release is recorded whatever ended it: here the trial ends E.
    if (r.giver_opened) {
      // Measured in the state the error left; an unstable state that measures no finite motion
      // is recorded as none (the record says E).
      const grasp::AxisSplit snap = motion::snapNow(wiring_->world, receiving, r, wiring_->grasps);
      const bool finite = std::isfinite(snap.angle) && std::isfinite(snap.displacement) &&
                          std::isfinite(snap.normal) && std::isfinite(snap.radial) &&
                          std::isfinite(snap.tangent);
      r.snap = finite ? snap : grasp::AxisSplit{};
      ref.recordHandoff(r, receiving, injected(), "E", ref.closures() + 1);
    }
    throw;
  }
  if (!r.closed) return watchStatus(result);  // stopped before the closure
  const int handoff = ref.countClosure();
  if (!r.stopped) ++result.handoffs;
  wiring_->log.add(wiring_->world,
                   std::string("closure PSM") + std::to_string(receiving + 1) + ": " +
                       grasp::toString(r.closure.kind) +
                       (r.closure.reason.empty() ? "" : " (" + r.closure.reason + ")") +
                       format(", squeeze %.1f N, depth %.2f mm", r.closure.squeeze,
                              1e3 * r.closure.depth_from_jaw_tip),
                   true);
  if (r.closure.kind == grasp::ClosureKind::kMissed) {
    ref.recordHandoff(r, receiving, injected(), "M", handoff);
    result.detail = "missed grasp: " + r.closure.reason;
    ref.closureMissed(result.detail);
    return ExecutionStatus::kMissedGrasp;
  }
  ref.closureHeld();  // a closure that holds makes a missed one good
  if (r.stopped) {
    const ExecutionStatus st = watchStatus(result);
    ref.recordHandoff(r, receiving, injected(), st == ExecutionStatus::kDropped ? "D" : "I",
                      handoff);
    return st;
  }
  ref.recordHandoff(r, receiving, injected(), "", handoff);
  return ExecutionStatus::kCompleted;
}

ExecutionStatus ExecutionContext::follow(const motion::JointTrajectory& trajectory,
                                         ExecutionResult& result) {
  if (stopped()) return refuse(result);
  if (!motion::execute(wiring_->world, trajectory, wiring_->setup.limits,
                       wiring_->referee.monitor())) {
    return watchStatus(result);
  }
  return ExecutionStatus::kCompleted;
}

ExecutionStatus ExecutionContext::stepJoints(int arm, const robot::JointVector& q,
                                             std::optional<double> jaw, int steps,
                                             ExecutionResult& result) {
  if (stopped()) return refuse(result);
  wiring_->world.setServoTarget(arm, q);
  if (jaw) wiring_->world.setJawTarget(arm, *jaw);
  for (int i = 0; i < steps; ++i) {
    wiring_->world.step();
    if (!wiring_->referee.check()) return watchStatus(result);
  }
  return ExecutionStatus::kCompleted;
}

ExecutionStatus ExecutionContext::refuse(ExecutionResult& result) const {
  const referee::PhysicsEvent& e = *wiring_->referee.stop();
  result.detail = e.detail;
  return statusOf(e.verdict);
}

ExecutionStatus ExecutionContext::watchStatus(ExecutionResult& result) {
  if (stopped()) return refuse(result);
  const std::optional<referee::PhysicsEvent> e = wiring_->referee.judge();
  if (!e) return ExecutionStatus::kCompleted;
  result.detail = e->detail;
  return statusOf(e->verdict);
}

ExecutionStatus ExecutionContext::checkHeld(int arm, ExecutionResult& result) {
  if (stopped()) return refuse(result);
  holdWith(arm);  // only logs a disagreement: the referee keeps its hold
  wiring_->referee.check();
  return watchStatus(result);
}

void ExecutionContext::log(std::string text) { wiring_->log.add(wiring_->world, std::move(text)); }

}  // namespace needlebench::execution
