#include "runner/trial.hpp"

#include <algorithm>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <new>

#include "execution/observation.hpp"
#include "execution/wiring.hpp"
#include "motion/handoff.hpp"
#include "motion/scene_validity.hpp"
#include "planning/planner.hpp"
#include "referee/event_log.hpp"
#include "referee/injector.hpp"
#include "referee/referee.hpp"
#include "runner/tracker_audit.hpp"
#include "runner/tracker_factory.hpp"
#include "sim/grip.hpp"
#include "sim/mujoco_messages.hpp"
#include "uncertainty/calibration.hpp"
#include "util/error.hpp"

namespace needlebench::runner {
namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Conditions with the same scene physics and arm motion share one compiled scene, arm setup and
// world per worker.
bool sameSetup(const description::ResolvedCondition& a, const description::ResolvedCondition& b) {
  return a.needle == b.needle && a.grasp.squeeze == b.grasp.squeeze &&
         a.grasp.friction == b.grasp.friction && a.simulation == b.simulation &&
         a.motion == b.motion && a.scene == b.scene;
}

bool sameGrasps(const description::GraspSetConfig& a, const description::GraspSetConfig& b) {
  return a.depths_m == b.depths_m && a.tilts_rad == b.tilts_rad && a.rolls_rad == b.rolls_rad &&
         a.arc_positions_rad == b.arc_positions_rad;
}

std::string describeState(const planning::HybridState& s) {
  char buf[160];
  const auto p = s.needle.translation();
  std::snprintf(buf, sizeof(buf), "PSM%d grasp %d at (%.1f, %.1f, %.1f) mm", s.arm + 1, s.grasp,
                1e3 * p.x(), 1e3 * p.y(), 1e3 * p.z());
  return buf;
}

// The class of a physics event the context recorded.
Outcome outcomeOfEvent(execution::ExecutionStatus s) {
  switch (s) {
    case execution::ExecutionStatus::kInsecureGrasp:
      return Outcome::kInsecureGrasp;
    case execution::ExecutionStatus::kMissedGrasp:
      return Outcome::kMissedGrasp;
    case execution::ExecutionStatus::kDropped:
      return Outcome::kDropped;
    case execution::ExecutionStatus::kCompleted:
    case execution::ExecutionStatus::kCorrectionFailed:
      break;
  }
  throw std::logic_error("a physics event is I, M or D");
}

ExecutorEnd executorEnd(execution::ExecutionStatus s) {
  switch (s) {
    case execution::ExecutionStatus::kCompleted:
      return ExecutorEnd::kCompleted;
    case execution::ExecutionStatus::kCorrectionFailed:
      return ExecutorEnd::kGaveUp;
    case execution::ExecutionStatus::kInsecureGrasp:
    case execution::ExecutionStatus::kMissedGrasp:
    case execution::ExecutionStatus::kDropped:
      break;
  }
  return ExecutorEnd::kClaimedEvent;
}

AxisMotion axisMotion(const grasp::AxisSplit& m) {
  return {m.angle, m.normal, m.radial, m.tangent, m.displacement};
}

util::SimulationFault faultOf(const char* kind) {
  util::SimulationFault fault;
  fault.kind = kind;
  return fault;
}

// Problems whose plan fails are redrawn (from the same stream) this many times.
constexpr int kProblemAttempts = 5;

}  // namespace

sim::SceneSpec sceneSpecFor(const description::ResolvedCondition& c) {
  sim::SceneSpec spec;
  spec.needle.shape.radius = c.needle.radius;
  spec.needle.shape.arc = c.needle.arc_rad;
  spec.needle.shape.wire_radius = 0.5 * c.needle.wire_diameter;
  spec.needle.shape.segments = c.needle.segments;
  spec.needle.material.youngs_modulus = c.needle.youngs_modulus;
  spec.grip.squeeze = c.grasp.squeeze;
  spec.grip.friction = c.grasp.friction;
  spec.timestep = c.simulation.timestep;
  spec.solver_iterations = c.simulation.solver_iterations;
  spec.solver_tolerance = c.simulation.solver_tolerance;
  spec.background = c.scene.background;
  return spec;
}

motion::MotionLimits motionLimitsFor(const description::MotionConfig& c) {
  motion::MotionLimits m;
  m.linear_speed = c.linear_speed;
  m.angular_speed = c.angular_speed;
  m.outer_joint_speed = c.outer_joint_speed;
  m.insertion_speed = c.insertion_speed;
  m.wrist_joint_speed = c.wrist_joint_speed;
  m.settle_time = c.settle_time;
  return m;
}

uncertainty::CalibrationSpec calibrationSpecFor(const description::CalibrationConfig& c) {
  std::array<double, 6> joints = c.sigma_joint_offset;
  for (double& s : joints) s *= c.scale;
  return {c.scale * c.sigma_base_rotation, c.scale * c.sigma_base_translation, joints};
}

void drawTrueArms(sim::World& world, const uncertainty::CalibrationSpec& spec, util::Rng& rng) {
  for (int arm = 0; arm < sim::kArms; ++arm) {
    const uncertainty::ArmCalibrationError e = uncertainty::drawArmError(spec, rng);
    sim::ArmError error;
    error.base = e.base;
    for (int i = 0; i < robot::kArmJoints; ++i) error.joint_offset(i) = e.joint_offset[i];
    world.setArmError(arm, error);
  }
}

grasp::ClosureSettings closureSettingsFor(const description::GraspConfig& c) {
  grasp::ClosureSettings s;
  s.min_normal_force = c.min_normal_force;
  s.close_command = c.close_command;
  s.open_command = c.open_command;
  s.close_time = c.close_time;
  s.open_time = c.open_time;
  s.still_angle = c.jaw_still_angle;
  s.still_time = c.jaw_still_time;
  return s;
}

execution::ExecutorParams executorParamsFor(const description::ExecutorConfig& c) {
  return execution::commonParametersFrom(c.parameters);
}

ConditionScene::ConditionScene(const description::ResolvedCondition& c)
    : scene(std::make_shared<const sim::SceneModel>(sceneSpecFor(c))),
      arms(motion::makeArmSetup(scene->spec(), motionLimitsFor(c.motion))),
      grasps(grasp::GraspSetSpec{c.grasp_set.arc_positions_rad, c.grasp_set.depths_m,
                                 c.grasp_set.tilts_rad, c.grasp_set.rolls_rad},
             scene->spec().needle.shape, scene->spec().jaw.length) {
  motion::ValidityOptions options;
  options.workspace_half_extent = c.planner.workspace_half_extent;
  options.workspace_centre = scene->spec().workspace_centre;
  validity = std::make_unique<motion::SceneValidity>(scene, arms, grasps, options);
}

// A worker's world for the scene, arms and grasp set of the conditions that share them.
struct PhysicsTrialRunner::Setup : ConditionScene {
  explicit Setup(const description::ResolvedCondition& c)
      : ConditionScene(c), made_for(c), world(std::make_unique<sim::World>(scene)) {}
  description::ResolvedCondition
      made_for;  // the condition it was built for (sameSetup decides sharing)
  std::unique_ptr<sim::World> world;
};

PhysicsTrialRunner::PhysicsTrialRunner()
    : PhysicsTrialRunner(execution::ExecutorRegistry::builtins()) {}
PhysicsTrialRunner::PhysicsTrialRunner(const execution::ExecutorRegistry& registry)
    : registry_(registry) {}
PhysicsTrialRunner::~PhysicsTrialRunner() = default;

namespace {
// Scenes (compiled model, collision twin, world, validity: ~200 MB) a runner keeps. A batch
// visits the conditions in order, so a worker needs one at a time; two spare a recompile when
// two conditions alternate (the step API, hand-made lists).
constexpr std::size_t kMaxSetups = 2;
}  // namespace

PhysicsTrialRunner::Setup& PhysicsTrialRunner::setupFor(const description::ResolvedCondition& c) {
  // Most recently used last; a hit moves to the back, a miss evicts the front when full.
  for (auto it = setups_.begin(); it != setups_.end(); ++it) {
    if (sameSetup(c, (*it)->made_for) && sameGrasps((*it)->made_for.grasp_set, c.grasp_set)) {
      std::rotate(it, it + 1, setups_.end());
      return *setups_.back();
    }
  }
  if (setups_.size() >= kMaxSetups) setups_.erase(setups_.begin());
  setups_.push_back(std::make_unique<Setup>(c));
  return *setups_.back();
}

TrialRecord PhysicsTrialRunner::run(const description::ResolvedCondition& c, int trial_index,
                                    std::uint64_t seed) {
  return runTraced(c, trial_index, seed, nullptr, nullptr);
}

std::unique_ptr<TrialSession> PhysicsTrialRunner::start(const description::ResolvedCondition& c,
                                                        int trial_index, std::uint64_t seed,
                                                        const TrialObserver* observer) {
  Setup& s = setupFor(c);
  return std::unique_ptr<TrialSession>(
      new TrialSession(s, render_rig_, c, trial_index, seed, observer, fault_hook_));
}

TrialRecord PhysicsTrialRunner::runTraced(const description::ResolvedCondition& c, int trial_index,
                                          std::uint64_t seed, TrialTrace* trace,
                                          const TrialObserver* observer) {
  std::unique_ptr<TrialSession> session = start(c, trial_index, seed, observer);
  TrialRecord rec;
  bool faulted = false;
  if (!session->ready()) {
    rec = session->record({});
  } else {
    try {
      auto executor = registry_.make(c.executor.type, c.executor.parameters,
                                     execution::ExecutorSeed{session->executorSeed()});
      execution::ExecutionContext& ctx = session->context();
      ctx.log("plan: " + std::to_string(session->plan().states.size()) + " states, " +
              std::to_string(session->plan().handoffs()) + " handoffs");
      execution::ExecutionResult result;
      try {
        result = executor->run(session->plan(), ctx);
      } catch (const execution::TrackingLost& lost) {
        result.status = execution::ExecutionStatus::kCorrectionFailed;
        result.detail = lost.what();
      }
      // The drop window at the end, as during every command.
      if (result.status == execution::ExecutionStatus::kCompleted) session->awaitHold();
      rec = session->record(result);
    } catch (const sim::MujocoError& e) {
      rec = session->recordError(e);
      faulted = true;
    } catch (const util::SimulationError& e) {
      rec = session->recordError(e);
    } catch (const std::bad_alloc& e) {
      rec = session->recordError(util::SimulationError(std::string("out of memory: ") + e.what(),
                                                       faultOf("out of memory")));
      faulted = true;
    } catch (const execution::PrivilegedAccess& e) {
      // The method under test asked for the truth without the condition's leave: E, and why (a
      // refusal, not a fault: the world is as the last step left it).
      rec = session->recordError(util::SimulationError(e.what(), faultOf("privileged access")));
    } catch (const std::exception& e) {
      rec = session->recordError(
          util::SimulationError(std::string("exception: ") + e.what(), faultOf("exception")));
      faulted = true;
    }
  }
  if (trace) session->fillTrace(*trace);
  session.reset();
  // A trial that failed outside the physics' own checks may have left its world (or anything
  // else the setup holds) half-updated: the next trial gets freshly built ones, as a new worker
  // would, so that no other trial's result depends on the fault.
  if (faulted) setups_.clear();
  return rec;
}

TrialSession::TrialSession(PhysicsTrialRunner::Setup& setup,
                           std::shared_ptr<render::RenderRig>& render_rig,
                           const description::ResolvedCondition& c, int trial_index,
                           std::uint64_t seed, const TrialObserver* observer,
                           const PhysicsTrialRunner::FaultHook& fault_hook)
    : setup_(setup),
      condition_(c),
      t0_(Clock::now()),
      problem_rng_(util::makeStream(seed, "problem")),
      planner_rng_(util::makeStream(seed, "planner")),
      perturbation_rng_(util::makeStream(seed, "perturbation")),
      tracker_rng_(util::makeStream(seed, "tracker")),
      calibration_rng_(util::makeStream(seed, "calibration")),
      tools_rng_(util::makeStream(seed, "tools")),
      executor_seed_(util::makeStream(seed, "executor")()),
      planner_(c.planner),
      closure_(closureSettingsFor(c.grasp)),
      log_(std::make_unique<referee::EventLog>()) {
  TrialRecord& rec = base_;
  rec.condition = c.index;
  rec.trial = trial_index;
  rec.seed = seed;
  PhysicsTrialRunner::Setup& s = setup_;
  sim::World& world = *s.world;
  // A worker's validity outlives its trials: no grasp left over from an earlier trial's global
  // replanning (even one that ended in an exception) may change this trial's problem.
  s.validity->setExtraGrasp(std::nullopt);
  sim::World::StepObserver on_step = observer ? observer->on_step : nullptr;
  if (fault_hook) {
    on_step = [on_step, fault_hook, condition = c.index, trial_index](sim::World& w) {
      if (on_step) on_step(w);
      fault_hook(condition, trial_index, w);
    };
  }
  world.setStepObserver(on_step);

  // Problem and plan, as in the paper's Section VI.
  for (int attempt = 0; attempt < kProblemAttempts && !plan_.solved; ++attempt) {
    const auto generated = planning::generateProblem(*s.validity, planner_, problem_rng_);
    if (!generated) break;
    problem_ = *generated;
    plan_ =
        planning::planRegrasp(problem_.start, problem_.goal, *s.validity, planner_, planner_rng_);
    rec.planning_time += plan_.planning_time;
  }
  if (!plan_.solved) {
    TrialRecord ended = rec;
    ended.outcome = Outcome::kSimulationError;
    ended.detail =
        "no plan: " + (plan_.failure.empty() ? std::string("no valid problem") : plan_.failure);
    ended_ = ended;
    return;
  }
  if (observer && observer->on_plan) observer->on_plan(plan_.path, s.scene->spec());

  try {
    // The true arms of this trial: calibration and joint-offset error (none by default).
    drawTrueArms(world, calibrationSpecFor(c.calibration), calibration_rng_);
    std::string why;
    if (!motion::placeHeldNeedle(world, s.arms, s.grasps, closure_, problem_.start.arm,
                                 s.grasps[problem_.start.grasp], problem_.start.needle, &why)) {
      throw util::SimulationError("start state not placeable: " + why);
    }
    for (int arm = 0; arm < sim::kArms; ++arm) {
      const geometry::Pose believed = s.arms.base[static_cast<std::size_t>(arm)] *
                                      s.arms.kinematics.forward(world.armJoints(arm));
      rec.calibration_tip_error =
          std::max(rec.calibration_tip_error,
                   (world.toolTipPose(arm).translation() - believed.translation()).norm());
    }
    world.setStepObserver(on_step);
    const uncertainty::PerturbationSpec pert{c.perturbation.enabled,  c.perturbation.magnitude,
                                             c.perturbation.jitter,   c.perturbation.p_normal,
                                             c.perturbation.p_radial, c.perturbation.p_tangent,
                                             c.perturbation.hold};
    const referee::PerturbationMode mode =
        c.perturbation.mode == description::PerturbationMode::kPhysical
            ? referee::PerturbationMode::kPhysical
            : referee::PerturbationMode::kInjected;
    injector_ = std::make_unique<referee::PerturbationInjector>(pert, mode, perturbation_rng_);
    if ((looksAtImages(c.tracker.type) || c.tracker.tools) && !render_rig) {
      render_rig = std::make_shared<render::RenderRig>();
    }
    TrackerKit kit = makeTracker(c.tracker, s.scene->spec(), world, tracker_rng_, render_rig);
    tracker_ = std::move(kit.tracker);
    tools_ = makeToolLocalizer(c.tracker, tools_rng_);
    // The runner's audit of the tracker against the truth, along the true endoscope's axis.
    audited_ = std::make_unique<AuditedTracker>(
        *tracker_, world, -sim::endoscopeCameraPose(s.scene->spec(), 0).linear().col(2));
    // The referee watches the start arm's hold from here on, and every physics step of the
    // execution whatever command causes it (the observers set before it still see each step).
    referee_ = std::make_unique<referee::Referee>(
        world, s.grasps, closure_,
        grasp::SlipTolerance{c.grasp.slip_position, c.grasp.slip_rotation, c.grasp.drop_time},
        *injector_, *log_, plan_.path.handoffs(), problem_.start.arm);
    world.setStepObserver([judge = referee_.get(), on_step](sim::World& w) {
      judge->afterStep(w);
      if (on_step) on_step(w);
    });
    execution::ExecutionWiring wiring{world,       s.arms,    s.grasps, closure_, *referee_,
                                      *s.validity, *audited_, *log_,    planner_, &planner_rng_,
                                      {},          {},        {}};
    wiring.tracking_retry = retryPolicyFor(c.tracker, world.timestep());
    wiring.privileged = c.executor.privileged;
    wiring.tools = tools_.get();
    wiring.sensors = kit.sensors;
    if (tools_) {
      tool_audit_ = std::make_unique<ToolLookAudit>(*tools_, s.arms,
                                                    sim::endoscopeCameraPose(s.scene->spec(), 0),
                                                    kit.sensors.hand_eye_error);
      wiring.on_tool_look = [this, &world] { tool_audit_->record(world); };
    }
    if (observer) {
      wiring.on_segment = observer->on_segment;
      wiring.on_observation = observer->on_observation;
    }
    context_ = std::make_unique<execution::ExecutionContext>(wiring, executorParamsFor(c.executor));
  } catch (const util::SimulationError& e) {
    ended_ = recordError(e);
  }
}

std::vector<TrialEvent> TrialSession::events() const {
  std::vector<TrialEvent> out;
  for (const referee::Event& e : log_->events()) out.push_back({e.time, e.text, e.truth});
  return out;
}

std::optional<TrialSession::PhysicsVerdict> TrialSession::physicsEvent() const {
  if (!referee_) return std::nullopt;
  const std::optional<referee::PhysicsEvent> e = referee_->physicsEvent();
  if (!e) return std::nullopt;
  PhysicsVerdict v;
  v.status = execution::statusOf(e->verdict);
  v.detail = e->detail;
  v.time = e->time;
  return v;
}

void TrialSession::awaitHold() {
  if (referee_) referee_->awaitHold();
}

TrialSession::~TrialSession() {
  context_.reset();  // before the validity, tracker and watch it refers to
  setup_.world->setStepObserver(nullptr);
}

execution::ExecutionContext& TrialSession::context() {
  if (!context_) throw std::logic_error("TrialSession::context: the trial is not ready");
  return *context_;
}

const ConditionScene& TrialSession::scene() const { return setup_; }
const sim::World& TrialSession::world() const { return *setup_.world; }
sim::World& TrialSession::world() { return *setup_.world; }

TrialRecord TrialSession::recordError(const std::string& what) {
  return recordError(util::SimulationError(what));
}

TrialRecord TrialSession::recordError(const util::SimulationError& error) {
  // Asked again (the step API's outcome()), the same record: MuJoCo's messages and the error
  // line go into the event log once.
  if (error_record_) return *error_record_;
  const util::SimulationFault& fault = error.fault();
  // The time before MuJoCo reset the state (the world's clock restarted at the reset).
  const double time = std::isfinite(fault.time) ? fault.time : setup_.world->time();
  std::vector<std::string> messages = fault.messages;
  for (std::string& m : sim::takeMujocoMessages()) messages.push_back(std::move(m));
  for (const std::string& m : messages) log_->add(time, "MuJoCo: " + m);
  log_->add(time, std::string("simulation error: ") + error.what());
  TrialRecord rec = base_;
  rec.outcome = Outcome::kSimulationError;
  rec.detail = error.what();
  rec.sim_time = time;
  rec.error_kind = fault.kind.empty() ? "simulation error" : fault.kind;
  rec.error_dof = fault.dof;
  rec.error_joint = fault.joint;
  for (const referee::Event& e : log_->events()) rec.events.push_back({e.time, e.text, e.truth});
  if (injector_) rec.perturbations = injector_->count();
  rec.wall_time = since(t0_);
  addReleases(rec);
  error_record_ = rec;
  return rec;
}

void TrialSession::addReleases(TrialRecord& rec) const {
  if (tool_audit_) {
    const ToolAudit tools = tool_audit_->audit();
    rec.tool_localizing = true;
    rec.tool_looks = tools.looks;
    rec.tool_tip_error = tools.tip_error;
  }
  if (!context_) return;
  // LPC's from its parameters, or the policy an executor set itself (a Python executor).
  rec.reobserving =
      description::reobserves(condition_.executor) || context_->reobservation().enabled;
  const execution::ReobserveStats& reobserved = context_->reobservations();
  rec.reobservations = reobserved.count;
  rec.reobservation_time = reobserved.time;
  rec.reobservations_declined = reobserved.declined;
  for (const referee::ReleaseRecord& r : referee_->releases()) {
    ReleaseMotion m;
    m.handoff = r.handoff;
    m.arm = r.receiving_arm;
    m.injected = r.injected;
    m.angle = r.motion.angle;
    m.normal = r.motion.normal;
    m.radial = r.motion.radial;
    m.tangent = r.motion.tangent;
    m.displacement = r.motion.displacement;
    m.released = r.released;
    m.stopped = r.stopped;
    m.closure = axisMotion(r.closure);
    m.closure_world = axisMotion(r.closure_world);
    if (r.injected) {
      m.axis = uncertainty::toString(r.axis);
      m.drawn = r.perturbation.drawn;
      m.applied = r.perturbation.applied;
      m.axis_tilt = r.perturbation.axis_tilt;
      m.stopped_by = r.perturbation.stopped_by;
    }
    rec.releases.push_back(m);
  }
}

TrialRecord TrialSession::record(const execution::ExecutionResult& result) {
  if (ended_) {
    TrialRecord rec = *ended_;
    rec.wall_time = since(t0_);
    return rec;
  }
  TrialRecord rec = base_;
  const sim::World& world = *setup_.world;
  const ConditionScene& s = setup_;
  const TrackingAudit tracked = audited_->audit();
  rec.observations = tracked.observations;
  rec.lost_observations = tracked.lost;
  rec.tracking_depth_error = tracked.depth_error;
  rec.tracking_lateral_error = tracked.lateral_error;
  rec.tracking_rotation_error = tracked.rotation_error;
  rec.handoffs = result.handoffs;
  rec.corrections = result.corrections;
  rec.replanning_time = result.replanning_time;
  rec.perturbations = injector_->count();
  addReleases(rec);
  // The physics alone decides I, M and D (runner/outcome.hpp, classifyRun).
  const std::optional<PhysicsVerdict> event = physicsEvent();
  bool claimed = false;
  const std::optional<Outcome> decided = classifyRun(
      executorEnd(result.status),
      event ? std::optional<Outcome>(outcomeOfEvent(event->status)) : std::nullopt, &claimed);
  rec.outcome = decided ? *decided : Outcome::kSuccess;
  rec.detail = event ? event->detail : result.detail;
  if (claimed) {
    rec.detail = std::string("the executor reported ") + execution::toString(result.status) +
                 " without a physics event" + (result.detail.empty() ? "" : ": " + result.detail);
  }

  // Final state against the goal (ground truth): who holds the needle, its pose, the grasp.
  const planning::HybridState& goal = problem_.goal;
  const geometry::Pose needle = world.needlePose();
  const auto pose_err = geometry::poseError(needle, goal.needle);
  rec.final_position_error = pose_err.position;
  rec.final_rotation_error = pose_err.rotation;
  const geometry::Pose held = needle.inverse() * world.toolTipPose(goal.arm);
  const auto grasp_err = geometry::poseError(held, s.grasps.needleToTip(s.grasps[goal.grasp]));
  rec.grasp_position_error = grasp_err.position;
  rec.grasp_rotation_error = grasp_err.rotation;
  if (rec.outcome == Outcome::kSuccess) {
    FinalState final_state;
    final_state.goal_arm_holds = sim::holdsNeedle(world, goal.arm, closure_.min_normal_force);
    final_state.other_arm_holds = sim::holdsNeedle(world, 1 - goal.arm, closure_.min_normal_force);
    final_state.needle_position_error = pose_err.position;
    final_state.needle_rotation_error = pose_err.rotation;
    final_state.grasp_position_error = grasp_err.position;
    final_state.grasp_rotation_error = grasp_err.rotation;
    rec.outcome = classifyFinished(final_state, condition_.tolerance.position,
                                   condition_.tolerance.rotation, &rec.detail);
  }
  rec.sim_time = world.time();
  rec.wall_time = since(t0_);
  return rec;
}

void TrialSession::fillTrace(TrialTrace& trace) const {
  trace.events = events();
  if (plan_.solved) {
    trace.plan = plan_.path;
    trace.problem = describeState(problem_.start) + " -> " + describeState(problem_.goal);
  }
}

}  // namespace needlebench::runner
