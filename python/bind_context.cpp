// An executor's handle on its trial, needlebench.Context (execution::ExecutionContext through a
// ContextHandle), and Status, what its commands return. It observes (tracker, joint readings,
// jaw contacts), plans with the nominal kinematics, commands and reports. The truth answers only
// true_needle_pose / true_contacts, and only in a condition that asks for it by name; the
// runner's record (physics events, releases, the hold watch) has no attribute here: an executor
// learns of a slip, a drop or a missed closure from the status its command returns, and from
// `stopped`.
#include <pybind11/stl.h>

#include <optional>

#include "bind.hpp"
#include "context_handle.hpp"
#include "execution/lpc.hpp"
#include "execution/observation.hpp"
#include "execution/segments.hpp"

namespace py = pybind11;

namespace needlebench::python {
namespace {

using execution::ExecutionStatus;

py::dict paramsDict(const execution::ExecutorParams& p) {
  py::dict d;
  d["epsilon_position"] = p.epsilon_position;
  d["epsilon_rotation"] = p.epsilon_rotation;
  d["same_rs_rotation"] = p.same_rs_rotation;
  d["same_rs_insertion"] = p.same_rs_insertion;
  d["step_length"] = p.step_length;
  d["step_rotation"] = p.step_rotation;
  d["max_iterations"] = p.max_iterations;
  return d;
}

}  // namespace

void defineContext(py::module_& m) {
  py::enum_<ExecutionStatus>(m, "Status",
                             "What a command reports, and what an executor returns: COMPLETED or "
                             "CORRECTION_FAILED. I, M and D come from the runner's physics record "
                             "alone (a command that a slip, a drop or a missed closure stopped "
                             "returns it); an executor may pass a command's INSECURE_GRASP, "
                             "MISSED_GRASP or DROPPED on, and one returned without such an event "
                             "is recorded as F")
      .value("COMPLETED", ExecutionStatus::kCompleted)
      .value("CORRECTION_FAILED", ExecutionStatus::kCorrectionFailed)
      .value("INSECURE_GRASP", ExecutionStatus::kInsecureGrasp)
      .value("MISSED_GRASP", ExecutionStatus::kMissedGrasp)
      .value("DROPPED", ExecutionStatus::kDropped);

  using H = ContextHandle;
  using Release = py::call_guard<py::gil_scoped_release>;
  py::class_<H, std::shared_ptr<H>>(
      m, "Context", "An executor's handle on its trial (execution::ExecutionContext)")
      // Observes.
      .def(
          "observe",
          [](H& h, int arm, std::optional<int> planned_grasp) {
            return h.get().observe(arm, planned_grasp);
          },
          Release(), py::arg("arm"), py::arg("planned_grasp") = py::none(),
          "The tracker's estimate (one look, or more after lost ones; TrackingLost when all "
          "were lost), the arm's joint readings and the implied grasp; with planned_grasp the "
          "tracker's prior is where that grasp of `arm` puts the needle")
      .def(
          "estimate_needle", [](H& h) { return toMatrix(h.get().estimateNeedle()); }, Release())
      .def(
          "joints", [](H& h, int arm) { return Eigen::VectorXd(h.get().joints(arm)); },
          py::arg("arm"))
      .def("contacts", [](H& h) { return contactDict(h.get().contacts()); })
      // The simulation's truth: only where the experiment asks for it (executor: {privileged:
      // true}); PrivilegedAccess otherwise.
      .def_property_readonly("privileged", [](H& h) { return h.get().privileged(); })
      .def(
          "true_needle_pose", [](H& h) { return toMatrix(h.get().trueNeedlePose()); },
          "The true world_T_needle (privileged)")
      .def(
          "true_contacts", [](H& h) { return h.get().trueContacts(); },
          "What else touches the needle, e.g. 'table' (privileged)")
      .def_property_readonly("time", [](H& h) { return h.get().time(); })
      .def_property_readonly("params", [](H& h) { return paramsDict(h.get().params()); })
      .def_property_readonly("holding_arm", [](H& h) { return h.get().holdingArm(); })
      .def_property_readonly("grasp_count", [](H& h) { return h.get().grasps().size(); })
      .def("grasp_transform", [](H& h, int g) { return toMatrix(h.get().graspTransform(g)); })
      .def("working_toward",
           [](H& h, int index, const planning::HybridState& s) { h.get().workingToward(index, s); })
      .def("log", [](H& h, std::string text) { h.get().log(std::move(text)); })
      // Re-observation (src/execution/reobserve.hpp): from now on a low-confidence look at the
      // held needle first turns it into view. ValueError for a policy that does not validate.
      .def(
          "set_reobservation",
          [](H& h, bool enabled, double below, int max, double angle, double shift, double min_gain,
             bool go_back) {
            execution::ReobservePolicy p;
            p.enabled = enabled;
            p.below = below;
            p.max = max;
            p.angle = angle;
            p.shift = shift;
            p.min_gain = min_gain;
            p.go_back = go_back;
            h.get().setReobservation(p);
          },
          py::arg("enabled") = true, py::arg("below") = execution::ReobservePolicy{}.below,
          py::arg("max") = execution::ReobservePolicy{}.max,
          py::arg("angle") = execution::ReobservePolicy{}.angle,
          py::arg("shift") = execution::ReobservePolicy{}.shift,
          py::arg("min_gain") = execution::ReobservePolicy{}.min_gain,
          py::arg("go_back") = execution::ReobservePolicy{}.go_back,
          "Re-observation of low-confidence looks at the held needle (LPC's reobserve_* keys)")
      .def_property_readonly("reobservations",
                             [](H& h) {
                               const auto& st = h.get().reobservations();
                               py::dict d;
                               d["count"] = st.count;
                               d["time"] = st.time;
                               d["declined"] = st.declined;
                               return d;
                             })
      // Kinematics (nominal: what the executor believes) and planning; nothing moves.
      .def(
          "tool_tip",
          [](H& h, int arm, const Eigen::VectorXd& q) {
            const auto& a = h.get().arms();
            return toMatrix(a.base.at(static_cast<std::size_t>(arm)) *
                            a.kinematics.forward(jointsOf(q)));
          },
          py::arg("arm"), py::arg("q"), "world_T_tip of `arm` at joints q (nominal FK)")
      .def(
          "park", [](H& h, int arm) { return Eigen::VectorXd(h.get().arms().park.at(arm)); },
          py::arg("arm"), "Where the free arm waits")
      .def(
          "plan_transfer",
          [](H& h, int arm, const Eigen::VectorXd& q_start, const Matrix4& from, const Matrix4& to,
             const Matrix4& tip_T_needle, const Eigen::VectorXd& q_other, double jaw_other) {
            const auto q0 = jointsOf(q_start);
            const auto q1 = jointsOf(q_other);
            py::gil_scoped_release release;
            return h.get().planTransfer(arm, q0, toPose(from), toPose(to), toPose(tip_T_needle), q1,
                                        jaw_other);
          },
          py::arg("arm"), py::arg("q_start"), py::arg("from_pose"), py::arg("to"),
          py::arg("tip_T_needle"), py::arg("q_other"), py::arg("jaw_other") = 0.0,
          "A straight-line transfer as a MotionPlan (follow() runs its trajectory)")
      .def(
          "plan_handoff",
          [](H& h, int receiving, const Eigen::VectorXd& q_receiving,
             const Eigen::VectorXd& q_giving, const Matrix4& needle, const Matrix4& needle_T_tip) {
            const auto qr = jointsOf(q_receiving);
            const auto qg = jointsOf(q_giving);
            py::gil_scoped_release release;
            return h.get().planHandoff(receiving, qr, qg, toPose(needle), toPose(needle_T_tip));
          },
          py::arg("receiving"), py::arg("q_receiving"), py::arg("q_giving"), py::arg("needle"),
          py::arg("needle_T_tip"), "A HandoffPlan (run_handoff() runs it)")
      .def(
          "why_invalid", [](H& h, const planning::HybridState& s) { return h.get().whyInvalid(s); },
          py::arg("state"), "Why the planner would reject a state ('' when valid)")
      .def(
          "replan",
          [](H& h, const planning::HybridState& from, const planning::HybridState& goal,
             const std::optional<Matrix4>& observed_grasp) {
            std::optional<geometry::Pose> grasp;
            if (observed_grasp) grasp = toPose(*observed_grasp);
            planning::PlanResult r;
            {
              py::gil_scoped_release release;
              r = h.get().replan(from, goal, grasp);
            }
            ++h.result.replans;
            h.result.replanning_time += r.planning_time;
            return py::make_tuple(r.solved, r.solved ? py::cast(r.path) : py::none(), r.failure);
          },
          py::arg("from_state"), py::arg("goal"), py::arg("observed_grasp") = py::none(),
          "(solved, HybridPath or None, failure): a new plan with the trial's planner and its "
          "generator; with observed_grasp (needle_T_tip) `from_state` may use it as grasp index "
          "grasp_count")
      // Plans (the original trajectories; Algorithm 2; nothing moves).
      .def(
          "build_segments",
          [](H& h, const planning::HybridPath& plan) {
            std::vector<execution::Segment> segments;
            std::string why;
            bool ok = false;
            {
              py::gil_scoped_release release;
              ok = execution::buildSegments(plan, h.get(), h.get().joints(plan.states.front().arm),
                                            segments, why);
            }
            return py::make_tuple(ok, why, segments);
          },
          "(ok, why, [Segment]): the plan as the original joint trajectories")
      .def(
          "correct_handoff",
          [](H& h, const planning::HybridState& ideal, const planning::HybridState& target,
             const execution::Segment& original) {
            motion::HandoffPlan path;
            execution::HandoffCorrection c;
            {
              py::gil_scoped_release release;
              c = execution::correctHandoff(h.get(), ideal, target, original, path, h.result);
            }
            return py::make_tuple(
                std::string(execution::toString(c)),
                c == execution::HandoffCorrection::kFailure ? py::none() : py::cast(path));
          },
          "Algorithm 2 (C++): (branch, HandoffPlan or None)")
      .def(
          "correct_transfer",
          [](H& h, const planning::HybridState& target, bool is_goal) {
            py::gil_scoped_release release;
            return execution::correctTransfer(h.get(), target, is_goal, h.result);
          },
          "Algorithm 1 in C++ (for comparison): Succeeded (True) or Failure (False)")
      // Commands.
      .def(
          "hold_with", [](H& h, int arm) { h.get().holdWith(arm); }, py::arg("arm"))
      .def(
          "transfer",
          [](H& h, const execution::Observation& from, const Matrix4& to) {
            return h.get().transfer(from, toPose(to), h.result);
          },
          Release(), py::arg("from_observation"), py::arg("to"),
          "Primitive 1: the held needle from the observed pose to `to`")
      .def(
          "handoff_to",
          [](H& h, int grasp, bool last, bool last_segment) {
            return h.get().handoffTo(grasp, last, last_segment, h.result);
          },
          Release(), py::arg("grasp"), py::arg("last_handoff") = false,
          py::arg("last_segment") = false,
          "Primitive 2: hand the needle to the other arm with grasp index `grasp` (the giving arm "
          "does not park when last_segment). last_handoff is only the executor's own belief: "
          "the runner perturbs every release but the plan's final handoff")
      .def(
          "run_handoff",
          [](H& h, const motion::HandoffPlan& plan, int receiving, bool last, bool last_segment,
             bool check) {
            return h.get().runHandoff(plan, receiving, last, last_segment,
                                      check ? execution::RetreatPolicy::kCheckObservedNeedle
                                            : execution::RetreatPolicy::kAsPlanned,
                                      h.result);
          },
          Release(), py::arg("plan"), py::arg("receiving"), py::arg("last_handoff"),
          py::arg("last_segment"), py::arg("check_observed_needle") = true,
          "A planned handoff (plan_handoff, correct_handoff, Segment.handoff); last_handoff as "
          "for handoff_to: the executor's belief, not what decides the injection")
      .def(
          "follow",
          [](H& h, const motion::JointTrajectory& t) { return h.get().follow(t, h.result); },
          Release(), py::arg("trajectory"))
      .def(
          "step_joints",
          [](H& h, int arm, const Eigen::VectorXd& q, std::optional<double> jaw, int steps) {
            return h.get().stepJoints(arm, jointsOf(q), jaw, steps, h.result);
          },
          Release(), py::arg("arm"), py::arg("q"), py::arg("jaw") = py::none(),
          py::arg("steps") = 1, "Raw control: servo targets, then `steps` physics steps")
      .def("watch_status", [](H& h) { return h.get().watchStatus(h.result); })
      .def("check_held", [](H& h, int arm) { return h.get().checkHeld(arm, h.result); })
      .def_property_readonly(
          "stopped", [](H& h) { return h.get().stopped(); },
          "A slip or drop has ended the trial: commands move nothing any more")
      // Reports (counters of the record).
      .def("count_correction", [](H& h) { ++h.result.corrections; })
      .def_property(
          "detail", [](H& h) { return h.result.detail; },
          [](H& h, std::string text) { h.result.detail = std::move(text); },
          "The last failure's text; an executor sets it before returning a failure status")
      .def_property_readonly("handoffs", [](H& h) { return h.result.handoffs; })
      .def_property_readonly("corrections", [](H& h) { return h.result.corrections; });
}

}  // namespace needlebench::python
