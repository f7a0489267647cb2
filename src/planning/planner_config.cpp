#include "planning/planner_config.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace needlebench::planning {
namespace {

// Negated comparisons so that NaN fails too.
void require(bool ok, const char* field, const char* what, double value) {
  if (!ok) {
    throw std::invalid_argument(std::string("PlannerConfig.") + field + " must be " + what +
                                ", got " + std::to_string(value));
  }
}

}  // namespace

void PlannerConfig::validate() const {
  require(time_limit > 0.0, "time_limit", "> 0", time_limit);
  require(std::isfinite(range) && range > 0.0, "range", "finite and > 0", range);
  require(std::isfinite(rotation_weight) && rotation_weight >= 0.0, "rotation_weight",
          "finite and >= 0", rotation_weight);
  require(handoff_probability >= 0.0 && handoff_probability <= 1.0, "handoff_probability",
          "in [0, 1]", handoff_probability);
  require(goal_bias >= 0.0 && goal_bias <= 1.0, "goal_bias", "in [0, 1]", goal_bias);
  require(key_balance >= 0.0 && key_balance <= 1.0, "key_balance", "in [0, 1]", key_balance);
  require(workspace_centre.allFinite(), "workspace_centre", "finite", workspace_centre.norm());
  require(std::isfinite(workspace_half_extent) && workspace_half_extent > 0.0,
          "workspace_half_extent", "finite and > 0", workspace_half_extent);
  require(max_iterations >= 0, "max_iterations", ">= 0", max_iterations);
  require(handoff_attempts >= 1, "handoff_attempts", ">= 1", handoff_attempts);
}

}  // namespace needlebench::planning
