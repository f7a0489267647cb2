#include "referee/referee.hpp"

#include <cmath>

#include "sim/grip.hpp"
#include "util/format.hpp"

namespace needlebench::referee {

using util::format;

Referee::Referee(sim::World& world, const grasp::GraspSet& grasps,
                 const grasp::ClosureSettings& closure, const grasp::SlipTolerance& tolerance,
                 PerturbationInjector& injector, EventLog& log, int plan_handoffs, int start_arm)
    : world_(world),
      grasps_(grasps),
      injector_(injector),
      log_(log),
      watch_(closure, tolerance, grasps),
      final_handoff_(plan_handoffs) {
  watch_.startHold(world, start_arm);
}

bool Referee::check() { return watch_.check(world_); }

motion::StepMonitor Referee::monitor() { return watch_.monitor(); }

void Referee::afterStep(sim::World& world) {
  if (in_release_ || stop_) return;
  const int giving = watch_.watchedArm();
  if (giving < 0) return;
  const int receiving = 1 - giving;
  // Cheapest test first: this runs after every physics step. Until both arms have held the
  // needle together no release can happen (the receiver, which mostly holds nothing, first).
  if (!both_held_) {
    both_held_ = watch_.holds(world, receiving) && watch_.holds(world, giving);
    return;
  }
  // A primitive completes its own release, after the retreat (releaseCompleted). Otherwise the
  // giving jaws, commanded open, have let go of a needle the other jaws hold: a release.
  if (primitive_releasing_ || world.jawTarget(giving) <= 0.0 || watch_.holds(world, giving) ||
      !watch_.holds(world, receiving)) {
    return;
  }
  log_.add(world, "release: PSM" + std::to_string(giving + 1) + " let go while PSM" +
                      std::to_string(receiving + 1) + " holds (not a handoff primitive)");
  watch_.endHold(giving);
  const grasp::GraspReference at =
      grasp::captureGrasp(world, receiving, grasps_[0].depth, grasps_.jawLength());
  ReleaseRecord rec;
  rec.handoff = countClosure();
  rec.receiving_arm = receiving;
  rec.released = true;
  rec.injected = completeRelease(receiving, std::atan2(at.grasp_point.y(), at.grasp_point.x()));
  if (rec.injected) {
    rec.axis = injector_.drawn().back().axis;
    rec.perturbation = injector_.applied().back();
  }
  releases_.push_back(rec);
}

void Referee::giverOpens(int receiving) {
  watch_.endHold(1 - receiving);
  watch_.watch(receiving);
  primitive_releasing_ = true;
}

void Referee::releaseCompleted(int receiving, double grasp_arc_angle) {
  primitive_releasing_ = false;
  completeRelease(receiving, grasp_arc_angle);
}

bool Referee::completeRelease(int receiving, double arc) {
  both_held_ = false;
  ++released_;
  const bool perturb = injector_.injects() && released_ != final_handoff_;
  if (perturb) {
    in_release_ = true;
    try {
      injector_.inject(world_, receiving, grasps_, arc, log_);
    } catch (...) {
      in_release_ = false;
      throw;
    }
    in_release_ = false;
  }
  // The receiving grasp is watched from here on: the release and the injection are not slip.
  watch_.startHold(world_, receiving);
  return perturb;
}

void Referee::planReplaced(int handoffs, int from_arm, const geometry::Pose& from_needle) {
  const geometry::PoseError e = geometry::poseError(from_needle, world_.needlePose());
  if (from_arm != holder() || e.position > kReplanStartPosition ||
      e.rotation > kReplanStartRotation) {
    log_.add(world_,
             "replan from PSM" + std::to_string(from_arm + 1) +
                 format(" at %.1f mm / %.3f rad from the needle", 1e3 * e.position, e.rotation) +
                 " is not the state the needle is in: the final handoff stays the earlier plan's",
             true);
    return;
  }
  final_handoff_ = released_ + handoffs;
}

void Referee::closureMissed(const std::string& detail) {
  missed_ = PhysicsEvent{Verdict::kMissedGrasp, detail, world_.time()};
}

void Referee::recordHandoff(const motion::HandoffResult& r, int receiving, bool injected,
                            std::string stopped, int handoff) {
  ReleaseRecord rec;
  rec.handoff = handoff;
  rec.receiving_arm = receiving;
  rec.injected = injected;
  if (injected) {
    rec.axis = injector_.drawn().back().axis;
    rec.perturbation = injector_.applied().back();
  }
  rec.released = r.giver_opened;
  rec.stopped = std::move(stopped);
  rec.motion = r.snap;
  rec.closure = r.closure_in_jaws;
  rec.closure_world = r.closure_in_world;
  releases_.push_back(rec);
  log_.add(world_,
           std::string("closure PSM") + std::to_string(receiving + 1) + " re-oriented the needle " +
               format("%.4f rad in its jaws (Z_p %.2f, R_p %.2f, ", rec.closure.angle,
                      rec.closure.normal, rec.closure.radial) +
               format("T_p %.2f), %.4f rad / %.3f mm in the world", rec.closure.tangent,
                      rec.closure_world.angle, 1e3 * rec.closure_world.displacement),
           true);
  if (!rec.released) return;
  log_.add(world_,
           "release: needle moved " +
               format("%.4f rad in the receiving jaws (Z_p %.2f, R_p %.2f, ", r.snap.angle,
                      r.snap.normal, r.snap.radial) +
               format("T_p %.2f), %.3f mm at the grasp point", r.snap.tangent,
                      1e3 * r.snap.displacement) +
               (releases_.back().stopped.empty()
                    ? ""
                    : " (the handoff ended " + releases_.back().stopped + ")"),
           true);
}

std::optional<PhysicsEvent> Referee::judge() {
  if (stop_) return stop_;
  const int arm = watch_.watchedArm();
  PhysicsEvent e;
  switch (watch_.verdict()) {
    case grasp::HoldVerdict::kHolding:
      return std::nullopt;
    case grasp::HoldVerdict::kSlipped: {
      const std::string against = sim::otherNeedleContacts(world_, arm);
      e.verdict = Verdict::kInsecureGrasp;
      e.detail = "PSM" + std::to_string(arm + 1) +
                 format("'s grasp slipped %.2f mm / %.3f rad", 1e3 * watch_.slip().position,
                        watch_.slip().rotation) +
                 (against.empty() ? "" : " (the needle touches " + against + ")");
      break;
    }
    case grasp::HoldVerdict::kDropped:
      e.verdict = Verdict::kDropped;
      e.detail = format("needle dropped: neither jaw held it for %.0f ms",
                        1e3 * watch_.tolerance().drop_time);
      if (watch_.unheldSpeed() > HoldWatch::kEjectionSpeed) {
        e.detail += format("; ejected at %.2f m/s", watch_.unheldSpeed());
      }
      break;
  }
  log_.add(world_, e.detail, true);
  e.time = world_.time();
  stop_ = e;
  return stop_;
}

std::optional<PhysicsEvent> Referee::physicsEvent() const {
  if (stop_) return stop_;
  return missed_;
}

void Referee::awaitHold() {
  if (stop_ || watch_.watchedArm() < 0) return;
  // At most drop_time (and a step) of physics: the watch calls D within it unless an arm holds.
  const double until = world_.time() + watch_.tolerance().drop_time + world_.timestep();
  while (!watch_.held(world_) && world_.time() < until) {
    world_.step();
    if (!watch_.check(world_)) {
      judge();
      return;
    }
  }
}

}  // namespace needlebench::referee
