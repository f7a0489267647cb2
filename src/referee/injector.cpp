#include "referee/injector.hpp"

#include "util/format.hpp"

namespace needlebench::referee {

using util::format;

const char* toString(PerturbationMode mode) {
  return mode == PerturbationMode::kPhysical ? "physical" : "injected";
}

PerturbationInjector::PerturbationInjector(const uncertainty::PerturbationSpec& spec,
                                           PerturbationMode mode, util::Rng& rng)
    : spec_(spec), mode_(mode), rng_(rng) {
  spec_.validate();
}

void PerturbationInjector::inject(sim::World& world, int holding_arm, const grasp::GraspSet& grasps,
                                  double grasp_arc_angle, EventLog& log) {
  if (!injects()) return;
  const geometry::Pose needle = world.needlePose();
  const geometry::Pose frame = needle * geometry::arcFrame(grasps.shape(), grasp_arc_angle);
  const bool contact = spec_.hold == uncertainty::PerturbationHold::kContact;
  const uncertainty::AxisMask held =
      contact ? uncertainty::heldAxes(
                    frame, motion::padFrame(world, holding_arm, frame.translation()).out_of_plane)
              : uncertainty::kAllAxes;
  const uncertainty::Perturbation p = uncertainty::drawPerturbation(spec_, frame, rng_, held);
  const motion::AppliedPerturbation applied =
      motion::perturbNeedle(world, holding_arm, p, spec_.hold);
  drawn_.push_back(p);
  applied_.push_back(applied);
  ++count_;
  if (p.none_held) {
    log.add(world, "perturbation: no axis the receiving grasp holds has a positive weight", true);
    return;
  }
  log.add(
      world,
      std::string("perturbation about ") + uncertainty::toString(p.axis) +
          format(" axis, %.4f rad drawn: %.4f rad applied", p.angle, applied.applied) +
          (contact
               ? format(" (pad plane, axis turned %.4f rad into it)", applied.axis_tilt)
               : std::string(" (attached to PSM") + std::to_string(holding_arm + 1) + "'s jaws)") +
          (applied.stopped_by.empty() ? ""
                                      : "; stopped where the needle meets " + applied.stopped_by),
      true);
}

}  // namespace needlebench::referee
