#include "planning/hybrid_rrt_connect.hpp"

#include <algorithm>
#include <iterator>
#include <map>
#include <numeric>
#include <stdexcept>
#include <utility>

#include <ompl/base/goals/GoalState.h>
#include <ompl/datastructures/NearestNeighborsGNAT.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/geometric/PathGeometric.h>

#include "planning/hybrid_space.hpp"
#include "planning/random_pose.hpp"

namespace needlebench::planning {

namespace ob = ompl::base;
using geometry::Pose;
using geometry::Quat;
using geometry::Vec3;

struct HybridRRTConnect::Motion {
  HybridState state;
  Vec3 position;  // cached from state.needle for the metric
  Quat rotation;
  Motion* parent = nullptr;
  // Handoffs stack several nodes on one pose; the first of them stands for the pose in the
  // pose index and lists them all, so searches never meet exact ties between distinct nodes.
  Motion* pose_rep = nullptr;
  std::vector<Motion*> at_pose;  // on pose_rep only
};

struct HybridRRTConnect::Tree {
  using Index = ompl::NearestNeighbors<Motion*>;
  bool is_start = true;
  std::vector<std::unique_ptr<Motion>> motions;
  std::unique_ptr<Index> poses;                  // one pose_rep per distinct pose
  std::map<int, std::unique_ptr<Index>> by_key;  // all nodes, per arm * graspCount + grasp
  Motion* root = nullptr;
};

struct HybridRRTConnect::Connection {
  Motion* start_side;
  Motion* goal_side;
  bool identical;  // the two nodes are the same state, not joined by an edge
};

namespace {

bool sameBits(const Pose& a, const Pose& b) { return a.matrix() == b.matrix(); }

}  // namespace

HybridRRTConnect::HybridRRTConnect(const ob::SpaceInformationPtr& si,
                                   const HybridValidity& validity, const PlannerConfig& config,
                                   util::Rng& rng)
    : ob::Planner(si, "HybridRRTConnect"), validity_(validity), config_(config), rng_(rng) {
  config_.validate();
  specs_.recognizedGoal = ob::GOAL_STATE;
  specs_.directed = true;
}

HybridRRTConnect::~HybridRRTConnect() = default;

void HybridRRTConnect::setExactEndpoints(const HybridState& start, const HybridState& goal) {
  exact_start_ = start;
  exact_goal_ = goal;
}

void HybridRRTConnect::clear() {
  ob::Planner::clear();
  start_tree_.reset();
  goal_tree_.reset();
  iterations_ = 0;
  iteration_limit_hit_ = false;
  path_ = HybridPath();
}

std::unique_ptr<HybridRRTConnect::Tree> HybridRRTConnect::makeTree(bool is_start) const {
  auto tree = std::make_unique<Tree>();
  tree->is_start = is_start;
  return tree;
}

double HybridRRTConnect::distance(const Motion& a, const Motion& b) const {
  return (a.position - b.position).norm() +
         config_.rotation_weight * a.rotation.angularDistance(b.rotation);
}

bool HybridRRTConnect::newStateValid(const HybridState& s) const {
  return hybridStateValid(validity_, s);
}

bool HybridRRTConnect::treeEdgeValid(const Tree& tree, const HybridState& parent,
                                     const HybridState& child) const {
  // The goal tree is grown backwards: its edges run child -> parent when executed.
  const HybridState& from = tree.is_start ? parent : child;
  const HybridState& to = tree.is_start ? child : parent;
  const std::optional<Primitive> kind = primitiveKind(from, to);
  if (!kind) {
    return false;
  }
  // Both end states are known valid here, so only the primitive itself is checked.
  return *kind == Primitive::kTransfer ? validity_.transferValid(from, to.needle)
                                       : validity_.handoffValid(from, to.arm, to.grasp);
}

HybridRRTConnect::Motion* HybridRRTConnect::addMotion(Tree& tree, const HybridState& s,
                                                      Motion* parent, bool new_pose) {
  auto owned = std::make_unique<Motion>();
  Motion* m = owned.get();
  m->state = s;
  m->parent = parent;
  if (new_pose) {
    m->position = s.needle.translation();
    m->rotation = Quat(s.needle.linear());
    m->pose_rep = m;
    m->at_pose.push_back(m);
  } else {
    m->position = parent->position;
    m->rotation = parent->rotation;
    m->pose_rep = parent->pose_rep;
    m->pose_rep->at_pose.push_back(m);
  }
  tree.motions.push_back(std::move(owned));

  const auto make_index = [this]() -> std::unique_ptr<Tree::Index> {
    std::unique_ptr<Tree::Index> index;
    if (config_.nearest_neighbors == NearestNeighborsKind::kGnat) {
      index = std::make_unique<ompl::NearestNeighborsGNAT<Motion*>>();
    } else {
      index = std::make_unique<ompl::NearestNeighborsLinear<Motion*>>();
    }
    index->setDistanceFunction(
        [this](Motion* const& a, Motion* const& b) { return distance(*a, *b); });
    return index;
  };
  if (new_pose) {
    if (!tree.poses) {
      tree.poses = make_index();
    }
    tree.poses->add(m);
  }
  std::unique_ptr<Tree::Index>& by_key = tree.by_key[s.arm * validity_.graspCount() + s.grasp];
  if (!by_key) {
    by_key = make_index();
  }
  by_key->add(m);
  return m;
}

Pose HybridRRTConnect::steer(const Motion& from, const Pose& to, bool* reached) const {
  const Vec3 p_to = to.translation();
  const Quat q_to(to.linear());
  const double d_pos = (p_to - from.position).norm();
  const double d_rot = from.rotation.angularDistance(q_to);
  double t = 1.0;
  if (d_pos > config_.range) {
    t = config_.range / d_pos;
  }
  if (config_.rotation_weight > 0.0 && d_rot > config_.range / config_.rotation_weight) {
    t = std::min(t, config_.range / config_.rotation_weight / d_rot);
  }
  *reached = t >= 1.0;
  if (*reached) {
    return to;  // bit-exact, so a node can land exactly on the other tree's root
  }
  return geometry::makePose((1.0 - t) * from.position + t * p_to, from.rotation.slerp(t, q_to));
}

HybridRRTConnect::Motion* HybridRRTConnect::tryHandoff(Tree& tree, Motion* at) {
  const int grasps = validity_.graspCount();
  const int other_arm = kArmCount - 1 - at->state.arm;
  grasp_order_.resize(static_cast<size_t>(grasps));
  std::iota(grasp_order_.begin(), grasp_order_.end(), 0);
  const int tries = std::min(config_.handoff_attempts, grasps);
  for (int k = 0; k < tries; ++k) {
    // Partial Fisher-Yates: distinct random grasps.
    std::swap(grasp_order_[static_cast<size_t>(k)],
              grasp_order_[static_cast<size_t>(k + uniformIndex(rng_, grasps - k))]);
    const int grasp = grasp_order_[static_cast<size_t>(k)];
    const auto& here = at->pose_rep->at_pose;
    if (std::any_of(here.begin(), here.end(), [&](const Motion* m) {
          return m->state.arm == other_arm && m->state.grasp == grasp;
        })) {
      continue;  // already in the tree at this pose
    }
    const HybridState s{at->state.needle, other_arm, grasp};
    if (newStateValid(s) && treeEdgeValid(tree, at->state, s)) {
      return addMotion(tree, s, at, false);
    }
  }
  return nullptr;
}

std::vector<HybridRRTConnect::Motion*> HybridRRTConnect::extend(Tree& tree, const Tree& other) {
  const Pose sample =
      uniform01(rng_) < config_.goal_bias
          ? other.root->state.needle
          : uniformPose(config_.workspace_centre, config_.workspace_half_extent, rng_);
  Motion query;
  query.position = sample.translation();
  query.rotation = Quat(sample.linear());
  Motion* from = nullptr;
  if (uniform01(rng_) < config_.key_balance) {
    // Nearest among one (arm, grasp) drawn uniformly from those in the tree: a grasp reached by
    // a single handoff grows as fast as the one the tree started with.
    auto key = tree.by_key.begin();
    std::advance(key, uniformIndex(rng_, static_cast<int>(tree.by_key.size())));
    from = key->second->nearest(&query);
  } else {
    Motion* rep = tree.poses->nearest(&query);
    // Any node at that pose may extend, whichever arm and grasp it has.
    from = rep->at_pose[static_cast<size_t>(
        uniformIndex(rng_, static_cast<int>(rep->at_pose.size())))];
  }
  if (distance(*from, query) <= 0.0) {
    return {};  // already there
  }
  bool reached = false;
  const HybridState s{steer(*from, sample, &reached), from->state.arm, from->state.grasp};
  if (!newStateValid(s) || !treeEdgeValid(tree, from->state, s)) {
    return {};
  }
  std::vector<Motion*> added{addMotion(tree, s, from, true)};
  // Up to two handoffs in a row: changing the grasp on one arm takes two.
  for (int k = 0; k < 2 && uniform01(rng_) < config_.handoff_probability; ++k) {
    Motion* m = tryHandoff(tree, added.back());
    if (m == nullptr) {
      break;
    }
    added.push_back(m);
  }
  return added;
}

std::optional<HybridRRTConnect::Connection> HybridRRTConnect::connect(Tree& to, const Tree& from,
                                                                      Motion* n) {
  const auto joined = [&](Motion* b, bool identical) {
    return from.is_start ? Connection{n, b, identical} : Connection{b, n, identical};
  };
  // Transfer: RRT-Connect's greedy connect, stepping `to` toward n with n's arm and grasp.
  const auto key = to.by_key.find(n->state.arm * validity_.graspCount() + n->state.grasp);
  if (key != to.by_key.end()) {
    Motion* b = key->second->nearest(n);
    for (;;) {
      if (sameBits(b->state.needle, n->state.needle)) {
        return joined(b, true);
      }
      bool reached = false;
      const Pose target = steer(*b, n->state.needle, &reached);
      if (reached) {
        // n as a child of b in `to`: the same edge check as growing `to`.
        if (treeEdgeValid(to, b->state, n->state)) {
          return joined(b, false);
        }
        break;
      }
      const HybridState s{target, n->state.arm, n->state.grasp};
      if (!newStateValid(s) || !treeEdgeValid(to, b->state, s)) {
        break;
      }
      b = addMotion(to, s, b, true);
    }
  }
  // Handoff: `to` holds the needle at exactly n's pose with the other arm.
  if (to.poses && to.poses->size() > 0) {
    Motion* rep = to.poses->nearest(n);
    if (sameBits(rep->state.needle, n->state.needle)) {
      for (Motion* m : rep->at_pose) {
        if (m->state.arm != n->state.arm && treeEdgeValid(to, m->state, n->state)) {
          return joined(m, false);
        }
      }
    }
  }
  return std::nullopt;
}

void HybridRRTConnect::buildPath(const Connection& c) {
  std::vector<HybridState> states;
  for (const Motion* m = c.start_side; m != nullptr; m = m->parent) {
    states.push_back(m->state);
  }
  std::reverse(states.begin(), states.end());
  for (const Motion* m = c.identical ? c.goal_side->parent : c.goal_side; m != nullptr;
       m = m->parent) {
    states.push_back(m->state);
  }
  path_.states = std::move(states);
  path_.primitives.clear();
  for (size_t i = 0; i + 1 < path_.states.size(); ++i) {
    const std::optional<Primitive> kind = primitiveKind(path_.states[i], path_.states[i + 1]);
    if (!kind) {
      throw std::logic_error("HybridRRTConnect: tree edge is not a primitive");
    }
    path_.primitives.push_back(*kind);
  }
  if (pdef_) {
    auto path = std::make_shared<ompl::geometric::PathGeometric>(si_);
    ob::State* state = si_->allocState();
    for (const HybridState& s : path_.states) {
      toOmplState(s, state);
      path->append(state);
    }
    si_->freeState(state);
    pdef_->addSolutionPath(path, false, 0.0, getName());
  }
}

ob::PlannerStatus HybridRRTConnect::solve(const ob::PlannerTerminationCondition& ptc) {
  clear();
  HybridState start;
  HybridState goal;
  if (exact_start_) {
    start = *exact_start_;
  } else if (pdef_ && pdef_->getStartStateCount() > 0) {
    start = toHybridState(pdef_->getStartState(0));
  } else {
    return ob::PlannerStatus::INVALID_START;
  }
  if (exact_goal_) {
    goal = *exact_goal_;
  } else if (pdef_ && pdef_->getGoal()) {
    const auto goal_state = std::dynamic_pointer_cast<ob::GoalState>(pdef_->getGoal());
    if (!goal_state) {
      return ob::PlannerStatus::UNRECOGNIZED_GOAL_TYPE;
    }
    goal = toHybridState(goal_state->getState());
  } else {
    return ob::PlannerStatus::INVALID_GOAL;
  }
  if (!newStateValid(start)) {
    return ob::PlannerStatus::INVALID_START;
  }
  if (!newStateValid(goal)) {
    return ob::PlannerStatus::INVALID_GOAL;
  }

  start_tree_ = makeTree(true);
  goal_tree_ = makeTree(false);
  start_tree_->root = addMotion(*start_tree_, start, nullptr, true);
  goal_tree_->root = addMotion(*goal_tree_, goal, nullptr, true);
  // Regrasping in place at the start or goal pose is common: always offer a handoff at the roots.
  std::vector<std::pair<Tree*, Motion*>> fresh{{start_tree_.get(), start_tree_->root},
                                               {goal_tree_.get(), goal_tree_->root}};
  if (Motion* m = tryHandoff(*start_tree_, start_tree_->root)) {
    fresh.emplace_back(start_tree_.get(), m);
  }
  if (Motion* m = tryHandoff(*goal_tree_, goal_tree_->root)) {
    fresh.emplace_back(goal_tree_.get(), m);
  }
  for (const auto& [tree, n] : fresh) {
    Tree& other = tree->is_start ? *goal_tree_ : *start_tree_;
    if (const std::optional<Connection> c = connect(other, *tree, n)) {
      buildPath(*c);
      return ob::PlannerStatus::EXACT_SOLUTION;
    }
  }

  bool grow_start = true;
  for (;;) {
    // The cap first: when both end the search, report the reproducible reason.
    if (iterations_ >= config_.max_iterations) {
      iteration_limit_hit_ = true;
      break;
    }
    if (ptc) {
      break;
    }
    ++iterations_;
    Tree& a = grow_start ? *start_tree_ : *goal_tree_;
    Tree& b = grow_start ? *goal_tree_ : *start_tree_;
    grow_start = !grow_start;
    for (Motion* n : extend(a, b)) {
      if (const std::optional<Connection> c = connect(b, a, n)) {
        buildPath(*c);
        return ob::PlannerStatus::EXACT_SOLUTION;
      }
    }
  }
  return ob::PlannerStatus::TIMEOUT;
}

}  // namespace needlebench::planning
