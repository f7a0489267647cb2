// Regrasp planning in the hybrid state space: the entry point the executor and experiments use.
#pragma once

#include <optional>
#include <string>

#include "planning/hybrid_state.hpp"
#include "planning/planner_config.hpp"
#include "util/seed.hpp"

namespace needlebench::planning {

struct PlanResult {
  bool solved = false;
  // states[0] and states.back() are bit-for-bit the start and goal; consecutive states differ by
  // one primitive (handoff: identical needle pose, other arm; transfer: same arm and grasp).
  HybridPath path;
  double planning_time = 0.0;  // s, wall clock, including simplification
  long iterations = 0;         // tree extensions
  // Empty when solved, else "invalid start", "invalid goal", "timeout" (time_limit hit: not
  // reproducible) or "iteration limit" (max_iterations hit: reproducible).
  std::string failure;
};

// Plans start -> goal with HybridRRTConnect and, if config.simplify, simplifyPath. The result
// depends only on the arguments and the state of `rng`, unless the time limit is hit. Bad start
// or goal states are reported in the result; a bad config throws std::invalid_argument.
PlanResult planRegrasp(const HybridState& start, const HybridState& goal,
                       const HybridValidity& validity, const PlannerConfig& config, util::Rng& rng);

// A random regrasp problem as in the paper's Section VI: needle pose uniform in the workspace
// cube, arm and grasp uniform, redrawn until valid; the goal likewise, with an arm or grasp
// different from the start's. nullopt if either takes more than max_tries draws. Solvability is
// not checked.
struct RegraspProblem {
  HybridState start;
  HybridState goal;
};
std::optional<RegraspProblem> generateProblem(const HybridValidity& validity,
                                              const PlannerConfig& config, util::Rng& rng,
                                              int max_tries = 1000);

}  // namespace needlebench::planning
