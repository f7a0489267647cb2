// The runner's side of an executor's context: everything ExecutionContext hands out or drives,
// built by the trial (runner/trial.cpp) or a test. Not installed, and no member of the
// context returns it: an executor never sees it.
#pragma once

#include <functional>

#include "execution/executor.hpp"
#include "grasp/closure.hpp"
#include "grasp/grasp_set.hpp"
#include "motion/scene_validity.hpp"
#include "planning/planner.hpp"
#include "referee/event_log.hpp"
#include "referee/referee.hpp"
#include "sim/world.hpp"
#include "util/seed.hpp"
#include "vision/tracker.hpp"

namespace needlebench::execution {

struct ExecutionWiring {
  sim::World& world;
  const motion::ArmSetup& setup;
  const grasp::GraspSet& grasps;
  const grasp::ClosureSettings& closure;
  referee::Referee& referee;  // watches every step, perturbs releases, keeps the record
  motion::SceneValidity& validity;
  vision::NeedleTracker& tracker;
  referee::EventLog& log;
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
  vision::SensorSetup
      sensors{};  // the tracker's endoscope (vision::SensorView): rig, hand-eye error
};

// A referee verdict as the status a command returns.
ExecutionStatus statusOf(referee::Verdict verdict);

}  // namespace needlebench::execution
