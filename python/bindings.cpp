#include "bindings.hpp"

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <exception>
#include <optional>
#include <thread>

#include "context_handle.hpp"
#include "execution/lpc.hpp"
#include "execution/observation.hpp"
#include "execution/segments.hpp"
#include "experiment/batch.hpp"
#include "experiment/config.hpp"
#include "experiment/trial.hpp"
#include "render/render_rig.hpp"
#include "render/renderer.hpp"
#include "sim/mujoco_messages.hpp"
#include "util/error.hpp"
#include "util/utf8.hpp"

namespace py = pybind11;

namespace needlebench::python {
namespace {

using execution::ExecutionStatus;
// Poses cross as 4x4 arrays (read as dynamic matrices: pybind11's fixed-size Eigen caster
// trips GCC's -Wmaybe-uninitialized).
using Matrix4 = Eigen::MatrixXd;

Eigen::Matrix4d toMatrix(const geometry::Pose& p) { return p.matrix(); }
robot::JointVector jointsOf(const Eigen::VectorXd& q) {
  if (q.size() != robot::kArmJoints) {
    throw std::invalid_argument("joints are 6 numbers, got " + std::to_string(q.size()));
  }
  return robot::JointVector(q);
}

geometry::Pose toPose(const Matrix4& m) {
  if (m.rows() != 4 || m.cols() != 4) {
    throw std::invalid_argument("a pose is a 4x4 array, got " + std::to_string(m.rows()) + "x" +
                                std::to_string(m.cols()));
  }
  geometry::Pose p = geometry::Pose::Identity();
  p.matrix() = m;
  return p;
}

// A record as the dict of its trials.jsonl line.
py::object recordDict(const experiment::TrialRecord& r, const std::string& experiment,
                      const std::string& label) {
  return py::module_::import("json").attr("loads")(
      experiment::trialRecordJson(r, experiment, label));
}

py::dict contactDict(const execution::ContactSummary& c) {
  py::dict d;
  d["holds"] = py::make_tuple(c.holds[0], c.holds[1]);
  d["squeeze"] = py::make_tuple(c.squeeze[0], c.squeeze[1]);
  d["jaw"] = py::make_tuple(c.jaw[0], c.jaw[1]);
  return d;
}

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

// The registry a module function uses: the one given, or the module's.
const execution::ExecutorRegistry& registryOr(const py::object& given) {
  if (given.is_none()) {
    return py::module_::import("needlebench._core")
        .attr("registry")
        .cast<const execution::ExecutorRegistry&>();
  }
  return given.cast<const execution::ExecutorRegistry&>();
}

experiment::ExperimentConfig experimentOf(const py::object& e, const py::object& registry) {
  if (py::isinstance<experiment::ExperimentConfig>(e)) {
    return e.cast<experiment::ExperimentConfig>();
  }
  const std::string path = py::str(e);
  return experiment::loadExperiment(path, registryOr(registry));
}

// One trial driven step by step from Python (the step API): a runner of its own, the session
// of the current episode and the context handle its commands add to.
class StepTrial {
 public:
  StepTrial(experiment::ExperimentConfig config, int condition,
            const execution::ExecutorRegistry& registry)
      : config_(std::move(config)), condition_(condition), runner_(registry) {
    if (condition < 0 || condition >= static_cast<int>(config_.conditions.size())) {
      throw util::InputError("condition " + std::to_string(condition) + ": " + config_.source +
                             " has " + std::to_string(config_.conditions.size()) + " conditions");
    }
  }
  ~StepTrial() { end(); }

  // A new episode: trial `trial` of the condition with its batch seed, or the trial seed given.
  void reset(std::optional<std::uint64_t> seed, int trial) {
    end();
    const auto& c = config_.conditions[static_cast<std::size_t>(condition_)];
    const std::uint64_t s = seed ? *seed : experiment::seedOf(config_, condition_, trial);
    seed_ = s;
    session_ = runner_.start(c, trial, s);
    handle_ = std::make_shared<ContextHandle>(session_->ready() ? &session_->context() : nullptr);
    status_ = ExecutionStatus::kCompleted;
    error_.reset();
  }

  experiment::TrialSession& session() {
    if (!session_) throw std::runtime_error("call reset() first");
    return *session_;
  }
  std::shared_ptr<ContextHandle> context() {
    session();
    return handle_;
  }
  bool ready() { return session().ready(); }

  // Runs a command; the first failure ends the episode (later commands raise).
  template <class F>
  ExecutionStatus command(F&& f) {
    if (!session().ready()) throw std::runtime_error("the trial ended before it started");
    if (status_ != ExecutionStatus::kCompleted || error_) {
      throw std::runtime_error("the episode has ended (" +
                               std::string(execution::toString(status_)) + "): call reset()");
    }
    try {
      status_ = f(handle_->get(), handle_->result);
    } catch (const util::SimulationError& e) {
      error_ = e;  // with its fault: the E record's kind, DOF and joint, as the runner's
    } catch (const execution::TrackingLost& e) {
      lost(e);
    }
    return status_;
  }
  // The tracker's estimate; a track lost after the retries ends the episode as the runner ends
  // a trial (F, the reason as the detail) and raises TrackingLost.
  Eigen::Matrix4d estimate() {
    try {
      return toMatrix(session().context().estimateNeedle());
    } catch (const execution::TrackingLost& e) {
      lost(e);
      throw;
    }
  }
  void lost(const execution::TrackingLost& e) {
    if (status_ == ExecutionStatus::kCompleted) {
      status_ = ExecutionStatus::kCorrectionFailed;
      handle_->result.detail = e.what();
    }
  }
  void noteStatus(ExecutionStatus s) {
    if (status_ == ExecutionStatus::kCompleted) status_ = s;
  }

  py::object outcome() {
    experiment::TrialSession& s = session();
    const auto& c = config_.conditions[static_cast<std::size_t>(condition_)];
    experiment::TrialRecord r;
    if (error_) {
      r = s.recordError(*error_);
    } else {
      execution::ExecutionResult result = handle_ ? handle_->result : execution::ExecutionResult{};
      result.status = status_;
      r = s.record(result);
    }
    return recordDict(r, config_.name, c.label);
  }

  py::array_t<std::uint8_t> render(const std::string& camera, int width, int height, bool depth,
                                   py::array_t<float>* depth_out) {
    const sim::World& world = session().world();
    // The rig renders a copy of the state: rendering never touches the simulation.
    render::Renderer& renderer =
        rig_.prepare(world.model(), world.data(), width, height, render::RenderOptions{});
    const render::Frame frame = renderer.render(world.model(), rig_.scratch(), camera);
    py::array_t<std::uint8_t> rgb({frame.height, frame.width, 3});
    for (int r = 0; r < frame.height; ++r) {
      std::memcpy(rgb.mutable_data(r, 0, 0), frame.rgb.ptr<std::uint8_t>(r),
                  static_cast<std::size_t>(frame.width) * 3);
    }
    if (depth && depth_out) {
      py::array_t<float> d({frame.height, frame.width});
      for (int r = 0; r < frame.height; ++r) {
        std::memcpy(d.mutable_data(r, 0), frame.depth.ptr<float>(r),
                    static_cast<std::size_t>(frame.width) * sizeof(float));
      }
      *depth_out = d;
    }
    return rgb;
  }

  const experiment::ExperimentConfig& config() const { return config_; }
  int condition() const { return condition_; }
  ExecutionStatus status() const { return status_; }
  std::uint64_t seed() const { return seed_; }

 private:
  void end() {
    if (handle_) handle_->ctx = nullptr;
    handle_.reset();
    session_.reset();
  }
  experiment::ExperimentConfig config_;
  int condition_;
  experiment::PhysicsTrialRunner runner_;
  std::unique_ptr<experiment::TrialSession> session_;
  std::shared_ptr<ContextHandle> handle_;
  ExecutionStatus status_ = ExecutionStatus::kCompleted;
  std::uint64_t seed_ = 0;
  std::optional<util::SimulationError> error_;
  render::RenderRig rig_;  // declared last: its GL objects go before the session's world
};

py::dict observationDict(StepTrial& t) {
  experiment::TrialSession& s = t.session();
  py::dict d;
  if (!s.ready()) return d;
  execution::ExecutionContext& ctx = s.context();
  Eigen::Matrix4d needle;
  {
    py::gil_scoped_release release;  // a stereo tracker renders and fits
    needle = t.estimate();
  }
  d["needle"] = needle;
  Eigen::Matrix<double, 2, 6> q;
  q.row(0) = ctx.joints(0).transpose();
  q.row(1) = ctx.joints(1).transpose();
  d["joints"] = q;
  d["contacts"] = contactDict(ctx.contacts());
  d["holding_arm"] = ctx.holdingArm();
  d["time"] = ctx.time();
  return d;
}

}  // namespace

void defineModule(py::module_& m) {
  m.doc() =
      "needlebench: the dual-arm needle handoff testbench (MuJoCo, two dVRK PSMs). See "
      "python/README.md and the needlebench package.";

  // pybind11 looks numpy's C API up once, in a function-local static whose initializer imports
  // numpy, and an import lets go of the GIL: a first array made on two worker threads at once
  // deadlocks (one in the static's guard holding the GIL, the other in the import waiting for
  // it). Make the first arrays here, while the module is imported on one thread.
  py::array_t<double>(0);
  py::array_t<float>(0);
  py::array_t<std::uint8_t>(0);

  static py::exception<util::InputError>& input_error =
      py::register_exception<util::InputError>(m, "InputError", PyExc_ValueError);
  // A message may quote bad input that is not UTF-8 (a key with a stray byte): pybind11's own
  // translation would then raise InputError with an empty message. Undecodable bytes are kept as
  // \xNN instead, and the message is one line as in the CLI (util::oneLine). Tried before the
  // translator above: the last registered goes first.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const util::InputError& e) {
      const std::string what = util::oneLine(e.what());
      PyObject* text = PyUnicode_DecodeUTF8(what.data(), static_cast<Py_ssize_t>(what.size()),
                                            "backslashreplace");
      PyErr_SetObject(input_error.ptr(), text);
      Py_XDECREF(text);
    }
  });
  static py::exception<util::SimulationError>& simulation_error =
      py::register_exception<util::SimulationError>(m, "SimulationError", PyExc_RuntimeError);
  // A simulation error keeps its fault in Python (kind, dof, joint, time, messages, and
  // mju_error for MuJoCo's error path), so that a Python executor's command that hits one ends
  // the trial E with the same record as a C++ executor's (python_executor.cpp reads them back).
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const util::SimulationError& e) {
      const util::SimulationFault& f = e.fault();
      py::object error =
          py::reinterpret_borrow<py::object>(simulation_error)(py::str(util::oneLine(e.what())));
      error.attr("kind") = f.kind;
      error.attr("dof") = f.dof;
      error.attr("joint") = f.joint;
      error.attr("time") = f.time;
      error.attr("messages") = f.messages;
      error.attr("mju_error") = dynamic_cast<const sim::MujocoError*>(&e) != nullptr;
      PyErr_SetObject(simulation_error.ptr(), error.ptr());
    }
  });
  // Every look of the tracker lost the needle: uncaught in a Python executor, the trial ends F.
  py::register_exception<execution::TrackingLost>(m, "TrackingLost", PyExc_RuntimeError);
  py::register_exception<execution::PrivilegedAccess>(m, "PrivilegedAccess", PyExc_RuntimeError);

  py::enum_<ExecutionStatus>(m, "Status",
                             "What a command reports, and what an executor returns: COMPLETED or "
                             "CORRECTION_FAILED. I, M and D come from the trial's physics record "
                             "alone (Context.physics_event); an executor may pass a command's "
                             "INSECURE_GRASP, MISSED_GRASP or DROPPED on, and one returned "
                             "without such an event is recorded as F")
      .value("COMPLETED", ExecutionStatus::kCompleted)
      .value("CORRECTION_FAILED", ExecutionStatus::kCorrectionFailed)
      .value("INSECURE_GRASP", ExecutionStatus::kInsecureGrasp)
      .value("MISSED_GRASP", ExecutionStatus::kMissedGrasp)
      .value("DROPPED", ExecutionStatus::kDropped);

  // ---- Geometry --------------------------------------------------------------------------
  m.def(
      "pose_error",
      [](const Matrix4& a, const Matrix4& b) {
        const auto e = geometry::poseError(toPose(a), toPose(b));
        return py::make_tuple(e.position, e.rotation);
      },
      "(position m, rotation rad) between two 4x4 poses, as the executors measure it");
  m.def(
      "interpolate",
      [](const Matrix4& a, const Matrix4& b, double s) {
        return toMatrix(geometry::interpolate(toPose(a), toPose(b), s));
      },
      "Position lerp and orientation slerp from a (s=0) to b (s=1)");

  // ---- Plans -----------------------------------------------------------------------------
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
  py::class_<motion::HandoffPlan>(m, "HandoffPlan")
      .def_property_readonly("ok", &motion::HandoffPlan::ok)
      .def_readonly("detail", &motion::HandoffPlan::detail);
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

  // ---- The executor's context (execution/executor.hpp) -----------------------------------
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
          "Primitive 2: hand the needle to the other arm with grasp index `grasp` (no injected "
          "perturbation when last_handoff; the giving arm does not park when last_segment)")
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
          py::arg("last_segment"), py::arg("check_observed_needle") = true)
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
      .def_property_readonly(
          "physics_event",
          [](H& h) -> py::object {
            const auto e = h.get().physicsEvent();
            if (!e) return py::none();
            return py::make_tuple(e->status, e->detail, e->time);
          },
          "(Status, detail, time) of the physics event that decides I, M or D, or None")
      // Reports (counters of the record).
      .def("count_correction", [](H& h) { ++h.result.corrections; })
      .def_property(
          "detail", [](H& h) { return h.result.detail; },
          [](H& h, std::string text) { h.result.detail = std::move(text); },
          "The last failure's text; an executor sets it before returning a failure status")
      .def_property_readonly("handoffs", [](H& h) { return h.result.handoffs; })
      .def_property_readonly("corrections", [](H& h) { return h.result.corrections; });

  // ---- Registry, experiments, batches ----------------------------------------------------
  py::class_<execution::ExecutorRegistry>(m, "ExecutorRegistry")
      .def("names", &execution::ExecutorRegistry::names);
  {
    execution::ExecutorRegistry registry = execution::ExecutorRegistry::withBuiltins();
    addPythonExecutor(registry, PythonRuntime::hosted());
    m.attr("registry") = py::cast(std::move(registry));
  }

  py::class_<experiment::ExperimentConfig>(m, "Experiment")
      .def_readonly("name", &experiment::ExperimentConfig::name)
      .def_readonly("title", &experiment::ExperimentConfig::title)
      .def_readonly("source", &experiment::ExperimentConfig::source)
      .def_readonly("trials", &experiment::ExperimentConfig::trials)
      .def_readonly("master_seed", &experiment::ExperimentConfig::master_seed)
      .def_property_readonly("conditions",
                             [](const experiment::ExperimentConfig& c) {
                               std::vector<std::string> labels;
                               for (const auto& k : c.conditions) labels.push_back(k.label);
                               return labels;
                             })
      .def("executor",
           [](const experiment::ExperimentConfig& c, int k) {
             const auto& e = c.conditions.at(static_cast<std::size_t>(k)).executor;
             py::dict d;
             d["type"] = e.type;
             for (const auto& [key, value] : e.parameters.values()) {
               std::visit([&d, &key = key](const auto& v) { d[key.c_str()] = v; }, value);
             }
             return d;
           })
      .def("seed_of", &experiment::seedOf, py::arg("condition"), py::arg("trial"))
      .def(
          "set",
          [](experiment::ExperimentConfig& c, const std::string& assignment,
             const py::object& registry) {
            experiment::applySetting(c, assignment, registryOr(registry));
          },
          py::arg("assignment"), py::arg("registry") = py::none(),
          "--set SECTION.KEY=VALUE on every condition");

  m.def(
      "load_experiment",
      [](const std::string& path, const py::object& registry) {
        return experiment::loadExperiment(path, registryOr(registry));
      },
      py::arg("path"), py::arg("registry") = py::none(),
      "Loads an experiment file strictly (InputError 'FILE:LINE:COL: key ...' on bad input)");

  m.def(
      "run_batch",
      [](const py::object& e, const std::string& out, int jobs, std::optional<int> trials,
         std::optional<std::uint64_t> seed, std::vector<int> conditions, bool resume,
         const py::object& registry_arg) {
        const experiment::ExperimentConfig config = experimentOf(e, registry_arg);
        const execution::ExecutorRegistry& registry = registryOr(registry_arg);
        experiment::BatchOptions o;
        o.jobs = jobs;
        o.out_dir = out;
        o.quiet = true;
        o.resume = resume;
        o.trials_override = trials;
        o.seed_override = seed;
        o.only_conditions = std::move(conditions);
        o.registry = &registry;
        // Workers take the GIL only while a Python executor decides. The run directory gets
        // what `needlebench run` writes: trials.jsonl, the summaries and README.md. The run goes
        // on a thread of its own while this one looks for Ctrl-C (Python's signal handler runs
        // only on the main thread, with the GIL): then, as the CLI does, the workers finish
        // their trials, the summaries are written (incomplete) and KeyboardInterrupt is raised.
        std::atomic<bool> stop{false};
        std::atomic<bool> done{false};
        experiment::RunResult run;
        std::exception_ptr failure;
        const experiment::Metadata metadata = experiment::collectMetadata();
        std::thread runner([&] {
          try {
            run = experiment::runExperiments(
                {config},
                [&registry] { return std::make_unique<experiment::PhysicsTrialRunner>(registry); },
                o, metadata, &stop);
          } catch (...) {
            failure = std::current_exception();
          }
          done = true;
        });
        std::optional<py::error_already_set> interrupted;
        while (!done) {
          {
            py::gil_scoped_release release;
            for (int i = 0; i < 10 && !done; ++i) {
              std::this_thread::sleep_for(std::chrono::milliseconds(10));
            }
          }
          if (!interrupted && PyErr_CheckSignals() != 0) {
            interrupted.emplace();  // takes the KeyboardInterrupt, raised after the join
            stop = true;
          }
        }
        {
          py::gil_scoped_release release;
          runner.join();
        }
        if (failure) std::rethrow_exception(failure);
        if (interrupted) throw *interrupted;
        experiment::BatchResult result = std::move(run.batches.front());
        py::list records;
        for (const auto& r : result.records) {
          records.append(
              recordDict(r, result.config.name,
                         result.config.conditions[static_cast<std::size_t>(r.condition)].label));
        }
        return records;
      },
      py::arg("experiment"), py::arg("out"), py::arg("jobs") = 1, py::arg("trials") = py::none(),
      py::arg("seed") = py::none(), py::arg("conditions") = std::vector<int>{},
      py::arg("resume") = false, py::arg("registry") = py::none(),
      "Runs (or resumes) a batch as `needlebench run` does (OUT/<name>/trials.jsonl and "
      "summary.{md,csv,json}, OUT/README.md); returns the records as dicts");

  m.def(
      "run_trial",
      [](const py::object& e, int condition, int trial, const py::object& registry_arg) {
        const experiment::ExperimentConfig config = experimentOf(e, registry_arg);
        if (condition < 0 || condition >= static_cast<int>(config.conditions.size())) {
          throw util::InputError("no condition " + std::to_string(condition));
        }
        const auto& c = config.conditions[static_cast<std::size_t>(condition)];
        const execution::ExecutorRegistry& registry = registryOr(registry_arg);
        experiment::TrialRecord r;
        {
          py::gil_scoped_release release;
          experiment::PhysicsTrialRunner runner(registry);
          r = experiment::runOneTrial(runner, c, trial,
                                      experiment::seedOf(config, condition, trial));
        }
        return recordDict(r, config.name, c.label);
      },
      py::arg("experiment"), py::arg("condition"), py::arg("trial"),
      py::arg("registry") = py::none(), "One trial of a batch (same seed); its record as a dict");

  // ---- The step API ----------------------------------------------------------------------
  py::class_<StepTrial>(m, "Trial", "One trial driven step by step (reset, observe, act, outcome)")
      .def(py::init([](const py::object& e, int condition, const py::object& registry) {
             return std::make_unique<StepTrial>(experimentOf(e, registry), condition,
                                                registryOr(registry));
           }),
           py::arg("experiment"), py::arg("condition") = 0, py::arg("registry") = py::none(),
           py::keep_alive<1, 4>())
      .def(
          "reset",
          [](StepTrial& t, std::optional<std::uint64_t> seed, int trial) {
            {
              py::gil_scoped_release release;
              t.reset(seed, trial);
            }
            return observationDict(t);
          },
          py::arg("seed") = py::none(), py::arg("trial") = 0,
          "New episode: the trial's problem, plan and start state (batch seed of `trial`, or "
          "the trial seed given); returns the first observation")
      .def_property_readonly("ready", &StepTrial::ready)
      .def("observe", &observationDict, "estimate (4x4), joints (2x6), contacts, time")
      .def_property_readonly("context", &StepTrial::context)
      .def_property_readonly("plan", [](StepTrial& t) { return t.session().plan(); })
      .def_property_readonly("seed", &StepTrial::seed, "The trial seed of the episode")
      .def_property_readonly("goal", [](StepTrial& t) { return t.session().problem().goal; })
      .def_property_readonly("start", [](StepTrial& t) { return t.session().problem().start; })
      .def_property_readonly("status", &StepTrial::status)
      .def_property_readonly("events",
                             [](StepTrial& t) {
                               py::list out;
                               for (const auto& e : t.session().events()) {
                                 out.append(py::make_tuple(e.time, e.text));
                               }
                               return out;
                             })
      .def(
          "transfer_to",
          [](StepTrial& t, const Matrix4& to) {
            py::gil_scoped_release release;
            return t.command([&](execution::ExecutionContext& ctx, execution::ExecutionResult& r) {
              const int arm = ctx.holdingArm();
              return ctx.transfer(ctx.observe(arm), toPose(to), r);
            });
          },
          py::arg("to"), "Primitive 1 from the current estimate")
      .def(
          "handoff_to",
          [](StepTrial& t, int grasp, bool last, bool last_segment) {
            py::gil_scoped_release release;
            return t.command([&](execution::ExecutionContext& ctx, execution::ExecutionResult& r) {
              return ctx.handoffTo(grasp, last, last_segment, r);
            });
          },
          py::arg("grasp"), py::arg("last_handoff") = false, py::arg("last_segment") = false,
          "Primitive 2")
      .def(
          "step_joints",
          [](StepTrial& t, int arm, const Eigen::VectorXd& q, std::optional<double> jaw,
             int steps) {
            const robot::JointVector target = jointsOf(q);
            py::gil_scoped_release release;
            return t.command([&](execution::ExecutionContext& ctx, execution::ExecutionResult& r) {
              return ctx.stepJoints(arm, target, jaw, steps, r);
            });
          },
          py::arg("arm"), py::arg("q"), py::arg("jaw") = py::none(), py::arg("steps") = 1,
          "Raw joint targets for `arm`, then `steps` physics steps")
      .def("note_status", &StepTrial::noteStatus,
           "Records a status from commands run on `context` directly")
      .def("outcome", &StepTrial::outcome,
           "The runner's classification of the trial as it stands (a trials.jsonl record)")
      .def(
          "render",
          [](StepTrial& t, const std::string& camera, int width, int height) {
            return t.render(camera, width, height, false, nullptr);
          },
          py::arg("camera") = "endo_left", py::arg("width") = 640, py::arg("height") = 480,
          "An RGB frame: uint8 array H x W x 3")
      .def(
          "render_depth",
          [](StepTrial& t, const std::string& camera, int width, int height) {
            py::array_t<float> depth;
            t.render(camera, width, height, true, &depth);
            return depth;
          },
          py::arg("camera") = "endo_left", py::arg("width") = 640, py::arg("height") = 480,
          "Depth in metres along the optical axis: float32 array H x W (+inf: nothing)");
}

}  // namespace needlebench::python
