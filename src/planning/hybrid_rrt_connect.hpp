// Bidirectional RRT over the hybrid state space (RRT-Connect, as the paper's authors used,
// extended with handoff edges). Trees grow from the start and, backwards, from the goal state;
// goal-tree edges are checked in the order they will be executed (new -> existing).
//
// Iteration: sample a pose (goal bias: the other tree's root pose); take the nearest node overall
// or, with probability key_balance, the nearest of a random (arm, grasp) already in the tree (as
// the authors' sampler drew arm and grasp too); steer a transfer by at most `range`; at the new
// node try, with probability handoff_probability (twice at most), a handoff to a random grasp
// of the other arm. Every new node is then connected to the other tree: greedy transfers with
// its arm and grasp, or a handoff where the other tree holds the needle at exactly its pose.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include <ompl/base/Planner.h>

#include "planning/hybrid_state.hpp"
#include "planning/planner_config.hpp"
#include "util/seed.hpp"

namespace needlebench::planning {

class HybridRRTConnect : public ompl::base::Planner {
 public:
  // `si` should come from makeHybridSpaceInformation(validity, config). Every random draw comes
  // from `rng`; validity and rng must outlive the planner. Throws on a bad config.
  HybridRRTConnect(const ompl::base::SpaceInformationPtr& si, const HybridValidity& validity,
                   const PlannerConfig& config, util::Rng& rng);
  ~HybridRRTConnect() override;

  // Roots the trees at these states instead of the problem definition's, so the path starts and
  // ends bit-for-bit at the caller's poses (an OMPL state rounds them through a quaternion).
  void setExactEndpoints(const HybridState& start, const HybridState& goal);

  // Plans from scratch on every call, so the result depends only on the problem and the state of
  // the rng, unless ptc ends the search (a time limit is not reproducible; the iteration cap is).
  ompl::base::PlannerStatus solve(const ompl::base::PlannerTerminationCondition& ptc) override;
  void clear() override;

  long iterations() const { return iterations_; }
  bool iterationLimitHit() const { return iteration_limit_hit_; }
  // The unsimplified solution of the last successful solve(), else empty.
  const HybridPath& hybridPath() const { return path_; }

 private:
  struct Motion;
  struct Tree;
  struct Connection;

  std::unique_ptr<Tree> makeTree(bool is_start) const;
  double distance(const Motion& a, const Motion& b) const;
  bool newStateValid(const HybridState& s) const;
  // The edge between a tree node and its new child, checked in the order of execution.
  bool treeEdgeValid(const Tree& tree, const HybridState& parent, const HybridState& child) const;
  Motion* addMotion(Tree& tree, const HybridState& s, Motion* parent, bool new_pose);
  // Samples, steers the nearest node toward the sample, maybe hands off; the nodes added.
  std::vector<Motion*> extend(Tree& tree, const Tree& other);
  Motion* tryHandoff(Tree& tree, Motion* at);
  // Tries to join node n of tree `from` to tree `to` by transfers (adding intermediate nodes to
  // `to`) or by a handoff at n's pose.
  std::optional<Connection> connect(Tree& to, const Tree& from, Motion* n);
  void buildPath(const Connection& c);
  // At most `range` along the metric's position and rotation parts; exactly `to` if within.
  geometry::Pose steer(const Motion& from, const geometry::Pose& to, bool* reached) const;

  const HybridValidity& validity_;
  PlannerConfig config_;
  util::Rng& rng_;
  std::optional<HybridState> exact_start_;
  std::optional<HybridState> exact_goal_;
  std::unique_ptr<Tree> start_tree_;
  std::unique_ptr<Tree> goal_tree_;
  std::vector<int> grasp_order_;  // scratch for drawing handoff grasps without replacement
  long iterations_ = 0;
  bool iteration_limit_hit_ = false;
  HybridPath path_;
};

}  // namespace needlebench::planning
