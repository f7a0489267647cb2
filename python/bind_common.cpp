// The conversions the module's parts share (bind.hpp).
#include <pybind11/stl.h>

#include "bind.hpp"
#include "context_handle.hpp"
#include "runner/batch.hpp"

namespace py = pybind11;

namespace needlebench::python {

geometry::Pose toPose(const Matrix4& m) {
  if (m.rows() != 4 || m.cols() != 4) {
    throw std::invalid_argument("a pose is a 4x4 array, got " + std::to_string(m.rows()) + "x" +
                                std::to_string(m.cols()));
  }
  geometry::Pose p = geometry::Pose::Identity();
  p.matrix() = m;
  return p;
}

robot::JointVector jointsOf(const Eigen::VectorXd& q) {
  if (q.size() != robot::kArmJoints) {
    throw std::invalid_argument("joints are 6 numbers, got " + std::to_string(q.size()));
  }
  return robot::JointVector(q);
}

py::object recordDict(const runner::TrialRecord& r, const std::string& experiment,
                      const std::string& label) {
  return py::module_::import("json").attr("loads")(runner::trialRecordJson(r, experiment, label));
}

py::dict contactDict(const execution::ContactSummary& c) {
  py::dict d;
  d["holds"] = py::make_tuple(c.holds[0], c.holds[1]);
  d["squeeze"] = py::make_tuple(c.squeeze[0], c.squeeze[1]);
  d["jaw"] = py::make_tuple(c.jaw[0], c.jaw[1]);
  return d;
}

const execution::ExecutorRegistry& registryOr(const py::object& given) {
  if (given.is_none()) {
    return py::module_::import("needlebench._core")
        .attr("registry")
        .cast<const execution::ExecutorRegistry&>();
  }
  return given.cast<const execution::ExecutorRegistry&>();
}

description::ExperimentConfig experimentOf(const py::object& e, const py::object& registry) {
  if (py::isinstance<description::ExperimentConfig>(e)) {
    return e.cast<description::ExperimentConfig>();
  }
  const std::string path = py::str(e);
  return description::loadExperiment(path, registryOr(registry));
}

void refuseInsideExecutor(const char* call) {
  if (pythonExecutorsRunning() > 0) {
    throw execution::PrivilegedAccess(
        std::string("privileged access: ") + call +
        " inside a Python executor's run(): a trial of its own (the same seed, the same "
        "commands) would show it the outcome and the perturbations of the trial it is in");
  }
}

}  // namespace needlebench::python
