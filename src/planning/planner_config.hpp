// Settings of the hybrid regrasp planner.
#pragma once

#include "geometry/pose.hpp"

namespace needlebench::planning {

// Which nearest-neighbour structure the planner's trees use. Linear is exact and fully
// deterministic; GNAT is exact too but builds its pivots with OMPL's process-global RNG, so it
// is deterministic only up to exact distance ties (which the planner avoids creating).
enum class NearestNeighborsKind { kLinear, kGnat };

struct PlannerConfig {
  // s; when hit, the result may differ between runs. Infinity: no time limit, so only
  // max_iterations ends a search and every outcome is reproducible.
  double time_limit = 1.0;
  double range = 0.01;               // m, max transfer step per extension
  double rotation_weight = 0.02;     // m per rad in the SE(3) distance
  double handoff_probability = 0.3;  // of trying a handoff at a newly added node
  double goal_bias = 0.1;            // of sampling the other tree's root pose
  bool simplify = true;
  geometry::Vec3 workspace_centre{0.0, 0.0, 0.0};
  double workspace_half_extent = 0.03;  // m, cube sampled for the needle position
  int max_iterations = 200000;          // deterministic cap, unlike time_limit
  int handoff_attempts = 5;             // random grasps of the other arm tried per handoff
  // Probability that an extension starts from the nearest node of a uniformly drawn (arm, grasp)
  // already in the tree rather than the nearest node overall (0: plain RRT Voronoi bias).
  double key_balance = 0.5;
  NearestNeighborsKind nearest_neighbors = NearestNeighborsKind::kLinear;

  // Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

}  // namespace needlebench::planning
