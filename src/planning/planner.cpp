#include "planning/planner.hpp"

#include <cmath>
#include <memory>

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>

#include "planning/hybrid_rrt_connect.hpp"
#include "planning/hybrid_space.hpp"
#include "planning/path_simplifier.hpp"
#include "planning/random_pose.hpp"
#include "util/timing.hpp"

namespace needlebench::planning {

namespace ob = ompl::base;

PlanResult planRegrasp(const HybridState& start, const HybridState& goal,
                       const HybridValidity& validity, const PlannerConfig& config,
                       util::Rng& rng) {
  config.validate();
  const auto t0 = util::WallClock::now();
  PlanResult result;
  const auto elapsed = [&t0]() { return util::secondsSince(t0); };
  // Checked here too so a bad input never reaches OMPL (which needs graspCount() > 0).
  if (!hybridStateValid(validity, start)) {
    result.failure = "invalid start";
    result.planning_time = elapsed();
    return result;
  }
  if (!hybridStateValid(validity, goal)) {
    result.failure = "invalid goal";
    result.planning_time = elapsed();
    return result;
  }

  const ob::SpaceInformationPtr si = makeHybridSpaceInformation(validity, config);
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::ScopedState<> start_state(si);
  ob::ScopedState<> goal_state(si);
  toOmplState(start, start_state.get());
  toOmplState(goal, goal_state.get());
  pdef->setStartAndGoalStates(start_state, goal_state, 0.0);

  HybridRRTConnect planner(si, validity, config, rng);
  planner.setProblemDefinition(pdef);
  planner.setExactEndpoints(start, goal);
  planner.setup();
  // A timed condition cannot hold an infinite duration.
  const ob::PlannerStatus status = planner.solve(
      std::isinf(config.time_limit) ? ob::plannerNonTerminatingCondition()
                                    : ob::timedPlannerTerminationCondition(config.time_limit));
  result.iterations = planner.iterations();
  if (status == ob::PlannerStatus::EXACT_SOLUTION) {
    result.solved = true;
    result.path =
        config.simplify ? simplifyPath(planner.hybridPath(), validity) : planner.hybridPath();
  } else if (status == ob::PlannerStatus::INVALID_START) {
    result.failure = "invalid start";
  } else if (status == ob::PlannerStatus::INVALID_GOAL) {
    result.failure = "invalid goal";
  } else {
    result.failure = planner.iterationLimitHit() ? "iteration limit" : "timeout";
  }
  result.planning_time = elapsed();
  return result;
}

std::optional<RegraspProblem> generateProblem(const HybridValidity& validity,
                                              const PlannerConfig& config, util::Rng& rng,
                                              int max_tries) {
  config.validate();
  const int grasps = validity.graspCount();
  if (grasps <= 0) {
    return std::nullopt;
  }
  const auto draw = [&]() {
    HybridState s;
    s.needle = uniformPose(config.workspace_centre, config.workspace_half_extent, rng);
    s.arm = uniformIndex(rng, kArmCount);
    s.grasp = uniformIndex(rng, grasps);
    return s;
  };
  RegraspProblem problem;
  int tries = 0;
  do {
    if (tries++ >= max_tries) {
      return std::nullopt;
    }
    problem.start = draw();
  } while (!hybridStateValid(validity, problem.start));
  tries = 0;
  do {
    if (tries++ >= max_tries) {
      return std::nullopt;
    }
    problem.goal = draw();
  } while ((problem.goal.arm == problem.start.arm && problem.goal.grasp == problem.start.grasp) ||
           !hybridStateValid(validity, problem.goal));
  return problem;
}

}  // namespace needlebench::planning
