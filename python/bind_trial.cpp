// The step API, needlebench.Trial: one trial driven command by command from Python (a policy,
// a notebook, HandoffEnv). What it hands out is what a robot would have (the tracker's
// estimate, joint readings, jaw contacts, RGB frames, the plan, its own event lines) until the
// episode has ended; the runner's record mid-episode, an exact depth map and the referee's lines
// from the truth answer only a Trial made with privileged=True (or of a condition whose
// experiment says `executor: {privileged: true}`), and PrivilegedAccess otherwise.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cstring>
#include <optional>

#include "bind.hpp"
#include "context_handle.hpp"
#include "execution/observation.hpp"
#include "render/render_rig.hpp"
#include "render/renderer.hpp"
#include "runner/batch.hpp"
#include "runner/trial.hpp"
#include "util/error.hpp"

namespace py = pybind11;

namespace needlebench::python {
namespace {

using execution::ExecutionStatus;

[[noreturn]] void refuse(const std::string& call, const std::string& why) {
  throw execution::PrivilegedAccess("privileged access: Trial." + call + " " + why +
                                    ", which a real robot does not have; a Trial that means it "
                                    "says so by name (Trial(..., privileged=True))");
}

// One trial driven step by step from Python (the step API): a runner of its own, the session
// of the current episode and the context handle its commands add to.
class StepTrial {
 public:
  StepTrial(description::ExperimentConfig config, int condition,
            const execution::ExecutorRegistry& registry, bool privileged)
      : config_(std::move(config)), condition_(condition), runner_(registry) {
    if (condition < 0 || condition >= static_cast<int>(config_.conditions.size())) {
      throw util::InputError("condition " + std::to_string(condition) + ": " + config_.source +
                             " has " + std::to_string(config_.conditions.size()) + " conditions");
    }
    // By name, here or in the experiment; the context's privileged calls then answer too.
    auto& executor = config_.conditions[static_cast<std::size_t>(condition_)].executor;
    privileged_ = privileged || executor.privileged;
    executor.privileged = privileged_;
  }
  ~StepTrial() { close(); }

  // A new episode: trial `trial` of the condition with its batch seed, or the trial seed given.
  void reset(std::optional<std::uint64_t> seed, int trial) {
    close();
    const auto& c = config_.conditions[static_cast<std::size_t>(condition_)];
    const std::uint64_t s = seed ? *seed : runner::seedOf(config_, condition_, trial);
    seed_ = s;
    session_ = runner_.start(c, trial, s);
    handle_ = std::make_shared<ContextHandle>(session_->ready() ? &session_->context() : nullptr);
    status_ = ExecutionStatus::kCompleted;
    error_.reset();
    final_.reset();
    if (!session_->ready()) finish();  // no plan, or the start state could not be placed
  }

  runner::TrialSession& session() {
    if (!session_) throw std::runtime_error("call reset() first");
    return *session_;
  }
  std::shared_ptr<ContextHandle> context() {
    session();
    return handle_;
  }
  bool ready() { return session().ready(); }
  bool ended() {
    session();
    return final_.has_value();
  }
  bool privileged() const { return privileged_; }

  // Runs a command; a failure, or success by the runner's classification, ends the episode
  // (later commands raise).
  template <class F>
  ExecutionStatus command(F&& f) {
    if (!session().ready()) throw std::runtime_error("the trial ended before it started");
    if (final_) {
      throw std::runtime_error("the episode has ended (" +
                               std::string(1, runner::outcomeCode(final_->outcome)) +
                               "): call reset()");
    }
    try {
      status_ = f(handle_->get(), handle_->result);
    } catch (const util::SimulationError& e) {
      error_ = e;  // with its fault: the E record's kind, DOF and joint, as the runner's
    } catch (const execution::TrackingLost& e) {
      lost(e);
    }
    settle();
    return status_;
  }
  // The tracker's estimate; a track lost after the retries ends the episode as the runner ends
  // a trial (F, the reason as the detail) and raises TrackingLost.
  Eigen::Matrix4d estimate() {
    try {
      return toMatrix(session().context().estimateNeedle());
    } catch (const execution::TrackingLost& e) {
      lost(e);
      settle();
      throw;
    }
  }
  void noteStatus(ExecutionStatus s) {
    if (final_) return;
    if (status_ == ExecutionStatus::kCompleted) status_ = s;
    settle();
  }
  // The executor stops here, as one returning COMPLETED: the runner's end-of-trial drop window
  // (while no jaw holds the needle the physics steps until one does or the watch says D), then
  // the episode has ended.
  void end() {
    if (!session().ready() || final_) return;
    if (status_ == ExecutionStatus::kCompleted && !error_) {
      try {
        session().awaitHold();
      } catch (const util::SimulationError& e) {
        error_ = e;
      }
    }
    finish();
  }

  py::object outcome() {
    session();
    if (!final_ && !privileged_) {
      refuse("outcome()",
             "before the episode has ended (a failed command, success by the runner's "
             "classification, or end()) reads the simulation's truth: the true needle pose, "
             "the grasp and tracking errors, the injected perturbations");
    }
    runner::TrialRecord r = final_ ? *final_ : current();
    py::object d =
        recordDict(r, config_.name, config_.conditions[static_cast<std::size_t>(condition_)].label);
    if (privileged_) d["privileged"] = true;
    return d;
  }

  // The event log; without privilege only the executor's side of it (the referee's lines from
  // the truth, e.g. the injected perturbation's values, left out).
  py::list events() {
    py::list out;
    for (const auto& e : session().events()) {
      if (e.truth && !privileged_) continue;
      out.append(py::make_tuple(e.time, e.text));
    }
    return out;
  }

  py::array_t<std::uint8_t> render(const std::string& camera, int width, int height, bool depth,
                                   py::array_t<float>* depth_out) {
    if (depth && !privileged_) {
      refuse("render_depth()", "is an exact depth map, which no stereo endoscope gives");
    }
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

  ExecutionStatus status() const { return status_; }
  std::uint64_t seed() const { return seed_; }

 private:
  void lost(const execution::TrackingLost& e) {
    if (status_ == ExecutionStatus::kCompleted) {
      status_ = ExecutionStatus::kCorrectionFailed;
      handle_->result.detail = e.what();
    }
  }
  // The runner's classification of the trial as it stands.
  runner::TrialRecord current() {
    runner::TrialSession& s = session();
    if (error_) return s.recordError(*error_);
    execution::ExecutionResult result = handle_ ? handle_->result : execution::ExecutionResult{};
    result.status = status_;
    return s.record(result);
  }
  // Ends the episode after a failure, or once the runner would call the trial a success.
  void settle() {
    if (final_) return;
    runner::TrialRecord r = current();
    const bool failed = error_ || status_ != ExecutionStatus::kCompleted;
    if (failed || r.outcome == runner::Outcome::kSuccess) finish(std::move(r));
  }
  // The episode has ended: its record is kept, and the context commands nothing any more (an
  // ended episode's record cannot be read and then changed).
  void finish() { finish(current()); }
  void finish(runner::TrialRecord r) {
    final_ = std::move(r);
    if (handle_) handle_->ctx = nullptr;
  }
  void close() {
    if (handle_) handle_->ctx = nullptr;
    handle_.reset();
    session_.reset();
  }
  description::ExperimentConfig config_;
  int condition_;
  bool privileged_ = false;
  runner::PhysicsTrialRunner runner_;
  std::unique_ptr<runner::TrialSession> session_;
  std::shared_ptr<ContextHandle> handle_;
  ExecutionStatus status_ = ExecutionStatus::kCompleted;
  std::uint64_t seed_ = 0;
  std::optional<util::SimulationError> error_;
  std::optional<runner::TrialRecord> final_;  // the record at the episode's end
  render::RenderRig rig_;  // declared last: its GL objects go before the session's world
};

py::dict observationDict(StepTrial& t) {
  runner::TrialSession& s = t.session();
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

void defineTrial(py::module_& m) {
  py::class_<StepTrial>(m, "Trial",
                        "One trial driven step by step (reset, observe, act, end, outcome). "
                        "Without privileged=True it hands out what a robot has: outcome() "
                        "answers once the episode has ended, render_depth() not at all, events "
                        "holds the executor's own lines; PrivilegedAccess otherwise")
      .def(py::init(
               [](const py::object& e, int condition, const py::object& registry, bool privileged) {
                 refuseInsideExecutor("Trial()");
                 return std::make_unique<StepTrial>(experimentOf(e, registry), condition,
                                                    registryOr(registry), privileged);
               }),
           py::arg("experiment"), py::arg("condition") = 0, py::arg("registry") = py::none(),
           py::arg("privileged") = false, py::keep_alive<1, 4>())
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
      .def_property_readonly("privileged", &StepTrial::privileged,
                             "Made with privileged=True (or the condition's executor asks for "
                             "the truth by name)")
      .def_property_readonly("ended", &StepTrial::ended,
                             "The episode has ended (a failed command, success by the runner's "
                             "classification, or end()): outcome() answers, commands raise")
      .def("observe", &observationDict, "estimate (4x4), joints (2x6), contacts, time")
      .def_property_readonly("context", &StepTrial::context,
                             "The executor's Context of the episode (invalid once it has ended)")
      .def_property_readonly("plan", [](StepTrial& t) { return t.session().plan(); })
      .def_property_readonly("seed", &StepTrial::seed, "The trial seed of the episode")
      .def_property_readonly("goal", [](StepTrial& t) { return t.session().problem().goal; })
      .def_property_readonly("start", [](StepTrial& t) { return t.session().problem().start; })
      .def_property_readonly("status", &StepTrial::status)
      .def_property_readonly("events", &StepTrial::events,
                             "(time, text) lines of the event log: the executor's own; the "
                             "referee's lines from the truth (injected values, measured needle "
                             "motion) only when privileged")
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
          "Primitive 2 (last_handoff: the policy's own belief; the runner perturbs every release "
          "but the plan's final handoff)")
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
           "Records a status from commands run on `context` directly (a failure ends the "
           "episode, as does success by the runner's classification)")
      .def(
          "end",
          [](StepTrial& t) {
            py::gil_scoped_release release;
            t.end();
          },
          "Ends the episode as the runner ends a trial whose executor returned COMPLETED (the "
          "end-of-trial drop window first); outcome() then answers")
      .def("outcome", &StepTrial::outcome,
           "The runner's classification of the trial (a trials.jsonl record): once the episode "
           "has ended, or at any time when privileged (the record then says \"privileged\": true)")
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
          "Depth in metres along the optical axis: float32 array H x W (+inf: nothing); exact, "
          "as no stereo endoscope gives it: privileged only");
}

}  // namespace needlebench::python
