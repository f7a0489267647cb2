// The plans and what an executor observes, as values: the planner's HybridState and
// HybridPath, the tracker's Observation, the motion planner's MotionPlan, HandoffPlan and
// JointTrajectory, and a plan's Segment (Algorithm 2's original trajectories). Nothing here
// moves or reads the simulation.
#include <pybind11/stl.h>

#include "bind.hpp"
#include "execution/observation.hpp"
#include "execution/segments.hpp"

namespace py = pybind11;

namespace needlebench::python {

void definePlans(py::module_& m) {
  py::class_<planning::HybridState>(m, "HybridState")
      .def(py::init([](const Matrix4& needle, int arm, int grasp) {
             return planning::HybridState{toPose(needle), arm, grasp};
           }),
           py::arg("needle"), py::arg("arm"), py::arg("grasp"))
      .def_property_readonly("needle",
                             [](const planning::HybridState& s) { return toMatrix(s.needle); })
      .def_readonly("arm", &planning::HybridState::arm)
      .def_readonly("grasp", &planning::HybridState::grasp);
  py::class_<planning::HybridPath>(m, "HybridPath")
      .def_readonly("states", &planning::HybridPath::states)
      .def_property_readonly("primitives",
                             [](const planning::HybridPath& p) {
                               std::vector<std::string> out;
                               for (auto prim : p.primitives)
                                 out.push_back(planning::toString(prim));
                               return out;
                             })
      .def("handoffs", &planning::HybridPath::handoffs);
  py::class_<execution::Observation>(m, "Observation")
      .def_readonly("arm", &execution::Observation::arm)
      .def_property_readonly("needle",
                             [](const execution::Observation& o) { return toMatrix(o.needle); })
      .def_property_readonly(
          "tip_T_needle", [](const execution::Observation& o) { return toMatrix(o.tip_T_needle); })
      .def_property_readonly("q",
                             [](const execution::Observation& o) { return Eigen::VectorXd(o.q); })
      .def_readonly("confidence", &execution::Observation::confidence)
      .def_readonly("sigma_position", &execution::Observation::sigma_position)
      .def_readonly("sigma_rotation", &execution::Observation::sigma_rotation)
      .def_readonly("attempts", &execution::Observation::attempts);
  py::class_<motion::MotionPlan>(m, "MotionPlan")
      .def_property_readonly("ok", &motion::MotionPlan::ok)
      .def_readonly("detail", &motion::MotionPlan::detail)
      .def_readonly("trajectory", &motion::MotionPlan::trajectory);
  // Its legs, as planned (nominal kinematics): what raw joint control would follow.
  py::class_<motion::HandoffPlan>(m, "HandoffPlan")
      .def_property_readonly("ok", &motion::HandoffPlan::ok)
      .def_readonly("detail", &motion::HandoffPlan::detail)
      .def_readonly("to_pregrasp", &motion::HandoffPlan::to_pregrasp)
      .def_readonly("approach", &motion::HandoffPlan::approach)
      .def_readonly("retreat", &motion::HandoffPlan::retreat)
      .def_readonly("to_park", &motion::HandoffPlan::to_park)
      .def_property_readonly("needle",
                             [](const motion::HandoffPlan& p) { return toMatrix(p.needle); })
      .def_property_readonly("needle_T_tip",
                             [](const motion::HandoffPlan& p) { return toMatrix(p.needle_T_tip); });
  py::class_<motion::JointTrajectory>(m, "JointTrajectory")
      .def(py::init([](int arm, const Eigen::MatrixXd& q, const std::vector<double>& time) {
             if (q.cols() != robot::kArmJoints ||
                 static_cast<std::size_t>(q.rows()) != time.size()) {
               throw std::invalid_argument("JointTrajectory: q must be N x 6 with N times");
             }
             motion::JointTrajectory t;
             t.arm = arm;
             for (Eigen::Index i = 0; i < q.rows(); ++i) t.q.push_back(q.row(i).transpose());
             t.time = time;
             return t;
           }),
           py::arg("arm"), py::arg("q"), py::arg("time"))
      .def_readonly("arm", &motion::JointTrajectory::arm)
      .def_readonly("time", &motion::JointTrajectory::time)
      .def_property_readonly("q", [](const motion::JointTrajectory& t) {
        Eigen::MatrixXd q(static_cast<Eigen::Index>(t.q.size()), robot::kArmJoints);
        for (std::size_t i = 0; i < t.q.size(); ++i) {
          q.row(static_cast<Eigen::Index>(i)) = t.q[i].transpose();
        }
        return q;
      });
  py::class_<execution::Segment>(m, "Segment")
      .def_property_readonly(
          "primitive", [](const execution::Segment& s) { return planning::toString(s.primitive); })
      .def_property_readonly(
          "q_holding", [](const execution::Segment& s) { return Eigen::VectorXd(s.q_holding); })
      .def_readonly("transfer", &execution::Segment::transfer)
      .def_readonly("handoff", &execution::Segment::handoff);
}

}  // namespace needlebench::python
