// The module's parts, one file per topic (bindings.cpp calls them in this order), and the
// conversions they share. Internal to the Python layer.
//   bind_errors.cpp       InputError, SimulationError, TrackingLost, PrivilegedAccess
//   bind_geometry.cpp     pose_error, interpolate
//   bind_plans.cpp        HybridState, HybridPath, Observation, MotionPlan, HandoffPlan,
//                         JointTrajectory, Segment
//   bind_context.cpp      Status and Context, an executor's handle (no path to the truth)
//   bind_experiments.cpp  ExecutorRegistry, registry, Experiment, load_experiment, run_batch,
//                         run_trial
//   bind_trial.cpp        Trial, the step API
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include <string>

#include "description/config.hpp"
#include "execution/executor.hpp"
#include "execution/registry.hpp"
#include "runner/outcome.hpp"

namespace needlebench::python {

void defineErrors(pybind11::module_& m);
void defineGeometry(pybind11::module_& m);
void definePlans(pybind11::module_& m);
void defineContext(pybind11::module_& m);
void defineExperiments(pybind11::module_& m);
void defineTrial(pybind11::module_& m);

// Poses cross as 4x4 arrays (read as dynamic matrices: pybind11's fixed-size Eigen caster
// trips GCC's -Wmaybe-uninitialized).
using Matrix4 = Eigen::MatrixXd;
inline Eigen::Matrix4d toMatrix(const geometry::Pose& p) { return p.matrix(); }
geometry::Pose toPose(const Matrix4& m);
robot::JointVector jointsOf(const Eigen::VectorXd& q);  // std::invalid_argument unless 6

// A record as the dict of its trials.jsonl line.
pybind11::object recordDict(const runner::TrialRecord& r, const std::string& experiment,
                            const std::string& label);
pybind11::dict contactDict(const execution::ContactSummary& c);

// The registry a module function uses: the one given, or the module's.
const execution::ExecutorRegistry& registryOr(const pybind11::object& given);
// An Experiment, or the path of one loaded with that registry.
description::ExperimentConfig experimentOf(const pybind11::object& e,
                                           const pybind11::object& registry);

// A Python executor run by the batch runner cannot start a trial of its own: a second run of
// its own trial (same seed, same commands) would show it the outcome and the perturbations.
// Throws PrivilegedAccess naming `call` while any Python executor's run() is under way.
void refuseInsideExecutor(const char* call);

}  // namespace needlebench::python
