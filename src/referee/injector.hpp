// The paper's protocol (Section VI-A): a needle-pose perturbation drawn and applied at a release.
// Which releases get one is the referee's decision (referee/referee.hpp), never the executor's.
#pragma once

#include <vector>

#include "grasp/grasp_set.hpp"
#include "motion/handoff.hpp"
#include "referee/event_log.hpp"
#include "sim/world.hpp"
#include "uncertainty/perturbation.hpp"
#include "util/seed.hpp"

namespace needlebench::referee {

// Injected: the paper's protocol, drawn and applied at each release but the plan's final one.
// Physical: nothing is injected; the perturbation is whatever the release does to the needle.
enum class PerturbationMode { kInjected, kPhysical };
const char* toString(PerturbationMode mode);

// Draws and applies the perturbation in the spec's hold (uncertainty/perturbation.hpp): with
// contact, the axis is drawn among those the receiving pads hold (uncertainty::heldAxes of
// motion::padFrame); with attach, among all three, and the needle is attached to the receiving
// jaws until they next open.
class PerturbationInjector {
 public:
  PerturbationInjector(const uncertainty::PerturbationSpec& spec, PerturbationMode mode,
                       util::Rng& rng);
  // Perturbs the needle now held by `holding_arm` at arc angle `grasp_arc_angle` (rad), logging
  // the drawn and applied values as truth lines. Does nothing unless injects().
  void inject(sim::World& world, int holding_arm, const grasp::GraspSet& grasps,
              double grasp_arc_angle, EventLog& log);
  // Whether releases get an injected perturbation (injected mode, enabled).
  bool injects() const { return mode_ == PerturbationMode::kInjected && spec_.enabled; }
  int count() const { return count_; }
  const std::vector<uncertainty::Perturbation>& drawn() const { return drawn_; }
  const std::vector<motion::AppliedPerturbation>& applied() const { return applied_; }

 private:
  uncertainty::PerturbationSpec spec_;
  PerturbationMode mode_;
  util::Rng& rng_;
  int count_ = 0;
  std::vector<uncertainty::Perturbation> drawn_;
  std::vector<motion::AppliedPerturbation> applied_;
};

}  // namespace needlebench::referee
