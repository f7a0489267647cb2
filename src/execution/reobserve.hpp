// Re-observation (issue 16): when a look at the held needle comes back with low confidence (or
// lost), the holding arm turns the needle into view, looks again and goes on. The motion is
// chosen from what the robot has: the tracker's estimate of the needle, the arms' joint and jaw
// readings through the nominal kinematics and the nominal endoscope cameras. Candidate small
// motions of the held needle (rotations about the grasp point about the tip's three axes, and
// shifts across the left view) are scored by the share of the arc predicted in view and outside
// the instruments' predicted silhouettes (vision::VisibilityPredictor); the best one that gains
// enough is planned as a Cartesian transfer of the needle, collision-checked like any transfer,
// and executed by the context (ExecutionContext::look). Then the arm goes back where it was, the
// look's estimate carried back with the jaws by the nominal kinematics (go_back; otherwise the
// executor's correction brings the needle to its target from the new pose).
//
// The LPC executor turns it on with `executor: {type: lpc, reobserve: true, ...}` (registry.cpp);
// off by default, when nothing changes (no draw, no step, no planning).
#pragma once

#include <string>
#include <vector>

#include "motion/primitives.hpp"
#include "vision/instrument_mask.hpp"
#include "vision/visibility.hpp"

namespace needlebench::execution {

struct ReobservePolicy {
  bool enabled = false;
  // A look whose confidence is below this (or that is lost) re-observes.
  double below = 0.5;
  int max = 2;  // re-observation motions per look
  // The candidate motions: rotations of the needle about the grasp point by +-angle and
  // +-angle/2 about each axis of the holding tip, and shifts of +-shift along the left
  // endoscope image's axes (0: none).
  double angle = 0.3;    // rad
  double shift = 0.003;  // m
  // The predicted visible share a motion must add to be made.
  double min_gain = 0.05;
  // After the look, back to where the arm was (the estimate carried back by the kinematics);
  // false: the executor goes on from the new pose.
  bool go_back = true;

  // Throws std::invalid_argument naming the field.
  void validate() const;
};

// A candidate motion: where it takes the held needle and the holding arm (IK from the readings),
// and the share predicted in view there.
struct ReobserveCandidate {
  std::string motion;     // e.g. "turn +0.30 rad about the tip's x axis"
  geometry::Pose needle;  // predicted world_T_needle after the motion
  robot::JointVector q;   // the holding arm's joints there (IK)
  double share = 0.0;     // predicted visible share there
};

struct ReobserveChoice {
  double current_share = 0.0;                  // predicted where the needle is now
  std::vector<ReobserveCandidate> candidates;  // the reachable ones, best first
};

// Ranks the candidate motions of the needle (estimate `needle`) held by `arm` for the arms at
// `readings`: the holding arm's tip from its readings through the setup's nominal kinematics,
// the needle rigid in it. Unreachable candidates (IK, joint limits) are left out. No collision
// check here: the context plans the chosen one as a transfer.
ReobserveChoice rankReobserveMotions(const motion::ArmSetup& setup, int arm,
                                     const vision::ArmReadings& readings,
                                     const geometry::Pose& needle, const ReobservePolicy& policy,
                                     vision::VisibilityPredictor& predictor);

// What re-observation cost a trial: motions made and their simulated time (s); looks whose
// confidence called for one but no candidate gained enough or none was plannable.
struct ReobserveStats {
  int count = 0;
  double time = 0.0;  // s of simulated time moving
  int declined = 0;
};

}  // namespace needlebench::execution
