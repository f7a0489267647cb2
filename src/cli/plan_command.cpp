// `needlebench plan`: the regrasp problem and hybrid plan a trial seed gives, without the
// physics. Builds the condition's scene, D_grasp and validity and draws problem and plan from
// the same seed streams as runner::PhysicsTrialRunner, so for a trial's seed it shows the
// plan that trial executes.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "description/config.hpp"
#include "grasp/grasp_set.hpp"
#include "motion/handoff.hpp"
#include "motion/primitives.hpp"
#include "motion/scene_validity.hpp"
#include "planning/planner.hpp"
#include "render/camera.hpp"
#include "render/image_io.hpp"
#include "render/offscreen_context.hpp"
#include "render/renderer.hpp"
#include "runner/batch.hpp"
#include "runner/trial.hpp"
#include "sim/scene.hpp"
#include "sim/world.hpp"
#include "util/error.hpp"
#include "util/seed.hpp"

namespace needlebench::cli {
namespace {

// Mirrors kProblemAttempts of runner/trial.cpp: a problem whose plan fails is redrawn from
// the same stream this many times.
constexpr int kProblemAttempts = 5;
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

struct PlanOptions {
  std::string file;
  std::string name;
  int condition = 0;
  std::optional<std::uint64_t> seed;
  std::optional<int> trial;
  std::string json;
  std::string render_dir;
  std::string camera = "endo_left";
};

// The condition to plan for, its experiment's name and master seed.
struct Selected {
  std::string experiment = "defaults";
  std::uint64_t master_seed = description::ExperimentConfig{}.master_seed;
  description::ResolvedCondition condition;
};

Selected select(const PlanOptions& o, const execution::ExecutorRegistry& registry) {
  Selected sel;
  sel.condition.label = "defaults";
  if (o.file.empty()) return sel;
  const auto experiments = description::loadExperimentList(o.file, registry);
  const description::ExperimentConfig* config = &experiments.front();
  if (!o.name.empty()) {
    config = nullptr;
    for (const auto& e : experiments) {
      if (e.name == o.name) config = &e;
    }
    if (!config) throw util::InputError(o.file + ": no experiment named '" + o.name + "'");
  } else if (experiments.size() > 1) {
    throw util::InputError(o.file + ": holds several experiments; choose one with --name");
  }
  if (o.condition < 0 || o.condition >= static_cast<int>(config->conditions.size())) {
    throw util::InputError("--condition " + std::to_string(o.condition) + ": " + config->source +
                           " has " + std::to_string(config->conditions.size()) + " conditions");
  }
  sel.experiment = config->name;
  sel.master_seed = config->master_seed;
  sel.condition = config->conditions[static_cast<std::size_t>(o.condition)];
  return sel;
}

struct Attempt {
  planning::RegraspProblem problem;
  planning::PlanResult plan;
};

std::string stateLine(const planning::HybridState& s) {
  char buf[160];
  const geometry::Vec3 p = s.needle.translation();
  std::snprintf(buf, sizeof(buf), "PSM%d grasp %d at (%.1f, %.1f, %.1f) mm", s.arm + 1, s.grasp,
                1e3 * p.x(), 1e3 * p.y(), 1e3 * p.z());
  return buf;
}

std::string poseLine(const geometry::Pose& pose) {
  const geometry::Vec3 p = pose.translation();
  const geometry::Quat q(pose.linear());
  const Eigen::AngleAxisd aa(pose.linear());
  char buf[200];
  std::snprintf(buf, sizeof(buf),
                "needle (%.2f, %.2f, %.2f) mm, quat wxyz (%.4f, %.4f, %.4f, %.4f), "
                "%.1f deg about (%.3f, %.3f, %.3f)",
                1e3 * p.x(), 1e3 * p.y(), 1e3 * p.z(), q.w(), q.x(), q.y(), q.z(),
                aa.angle() * kRadToDeg, aa.axis().x(), aa.axis().y(), aa.axis().z());
  return buf;
}

nlohmann::json stateJson(const planning::HybridState& s, const grasp::GraspSet& grasps) {
  const geometry::Vec3 p = s.needle.translation();
  const geometry::Quat q(s.needle.linear());
  nlohmann::json j;
  j["arm"] = s.arm;
  j["arm_name"] = "PSM" + std::to_string(s.arm + 1);
  j["grasp"] = s.grasp;
  if (s.grasp >= 0 && s.grasp < grasps.size()) {
    const grasp::Grasp& g = grasps[s.grasp];
    j["grasp_description"] = grasp::describe(g);
    j["grasp_arc_rad"] = g.arc_angle;
    j["grasp_depth_m"] = g.depth;
    j["grasp_tilt_rad"] = g.tilt;
    j["grasp_roll_rad"] = g.roll;
  }
  j["needle_position_m"] = {p.x(), p.y(), p.z()};
  j["needle_quaternion_wxyz"] = {q.w(), q.x(), q.y(), q.z()};
  return j;
}

void writeJson(const std::string& path, const nlohmann::json& j) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    if (!f) throw util::InputError(path + ": cannot write");
    f << j.dump(2) << "\n";
    if (!f) throw util::InputError(path + ": cannot write");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw util::InputError(path + ": cannot write");
}

// One PNG per plan state: the needle at the state's pose, held by the state's arm, the other arm
// parked; the goal pose as a pale ghost.
void renderStates(const std::string& dir, const std::string& camera_name,
                  const planning::HybridPath& path, const runner::ConditionScene& s,
                  const grasp::ClosureSettings& closure) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    throw util::InputError(dir + ": cannot create directory");
  }
  sim::World world(s.scene);
  const int camera = render::cameraId(world.model(), camera_name);
  const geometry::NeedleShape& shape = s.scene->spec().needle.shape;
  std::vector<geometry::Pose> goal_segments;
  for (int i = 0; i < shape.segments; ++i) {
    goal_segments.push_back(path.states.back().needle * sim::needleSegmentRestPose(shape, i));
  }
  const double chord = 2.0 * shape.radius * std::sin(shape.arc / (2.0 * shape.segments));

  render::OffscreenContext gl;
  render::Renderer renderer(world.model(), 640, 480);
  renderer.addGhostNeedle(goal_segments, shape.wire_radius, chord);
  const int last = static_cast<int>(path.states.size()) - 1;
  for (int k = 0; k <= last; ++k) {
    const planning::HybridState& st = path.states[static_cast<std::size_t>(k)];
    std::string why;
    const bool placed = motion::placeHeldNeedle(world, s.arms, s.grasps, closure, st.arm,
                                                s.grasps[st.grasp], st.needle, &why);
    world.forward();
    render::Frame frame = renderer.render(world.model(), world.data(), camera);
    char caption[96];
    std::snprintf(caption, sizeof(caption), "state %d/%d  PSM%d grasp %d%s", k, last, st.arm + 1,
                  st.grasp, placed ? "" : "  (not placeable)");
    render::drawText(frame.rgb, caption, cv::Point(8, 20));
    char name[32];
    std::snprintf(name, sizeof(name), "state_%02d.png", k);
    render::writePng((std::filesystem::path(dir) / name).string(), frame.rgb);
    if (!placed)
      std::fprintf(stderr, "needlebench plan: state %d not placeable: %s\n", k, why.c_str());
  }
  std::printf("rendered %d states (%s) to %s/state_00.png ...\n", last + 1, camera_name.c_str(),
              dir.c_str());
}

void planCommand(const PlanOptions& o, const execution::ExecutorRegistry& registry) {
  if (!o.seed && !o.trial) throw util::InputError("plan: give --trial-seed S or --trial I");
  if (o.trial && *o.trial < 0) throw util::InputError("--trial must be >= 0");
  if (o.file.empty() && (o.condition != 0 || !o.name.empty())) {
    throw util::InputError("--condition and --name need --experiment FILE");
  }
  const Selected sel = select(o, registry);
  const description::ResolvedCondition& c = sel.condition;
  const std::uint64_t seed =
      o.seed ? *o.seed : util::trialSeed(sel.master_seed, o.condition, *o.trial);
  if (!o.render_dir.empty()) {
    // Check the camera name before planning, so a typo costs nothing.
    const sim::SceneModel probe(runner::sceneSpecFor(c));
    render::cameraId(probe.model(), o.camera);
  }

  const runner::ConditionScene s(c);
  const planning::PlannerConfig& planner = c.planner;
  // Same streams, same order of draws as PhysicsTrialRunner::runTraced.
  util::Rng problem_rng = util::makeStream(seed, "problem");
  util::Rng planner_rng = util::makeStream(seed, "planner");
  std::vector<Attempt> attempts;
  bool solved = false;
  bool no_problem = false;
  for (int attempt = 0; attempt < kProblemAttempts && !solved; ++attempt) {
    const auto generated = planning::generateProblem(*s.validity, planner, problem_rng);
    if (!generated) {
      no_problem = true;
      break;
    }
    Attempt a;
    a.problem = *generated;
    a.plan =
        planning::planRegrasp(a.problem.start, a.problem.goal, *s.validity, planner, planner_rng);
    solved = a.plan.solved;
    attempts.push_back(std::move(a));
  }

  double planning_time = 0;
  long iterations = 0;
  for (const auto& a : attempts) {
    planning_time += a.plan.planning_time;
    iterations += a.plan.iterations;
  }
  std::printf("experiment %s, condition %d (%s), trial seed %llu\n", sel.experiment.c_str(),
              o.condition, c.label.c_str(), static_cast<unsigned long long>(seed));
  std::printf("D_grasp %d grasps; planner time limit %.2f s, range %.1f mm, handoff p %.2f%s\n",
              s.grasps.size(), planner.time_limit, 1e3 * planner.range, planner.handoff_probability,
              planner.simplify ? ", simplified" : "");
  for (std::size_t i = 0; i < attempts.size(); ++i) {
    const auto& a = attempts[i];
    std::printf("attempt %zu: %s -> %s: %s, %.1f ms, %ld iterations\n", i + 1,
                stateLine(a.problem.start).c_str(), stateLine(a.problem.goal).c_str(),
                a.plan.solved ? "solved" : a.plan.failure.c_str(), 1e3 * a.plan.planning_time,
                a.plan.iterations);
  }
  if (no_problem) std::printf("no valid problem drawn (generateProblem gave up)\n");

  nlohmann::json j;
  j["experiment"] = sel.experiment;
  j["experiment_file"] = o.file;
  j["condition"] = o.condition;
  j["label"] = c.label;
  j["seed"] = seed;
  j["solved"] = solved;
  j["planning_time_s"] = planning_time;
  j["iterations"] = iterations;
  j["attempts"] = nlohmann::json::array();
  for (const auto& a : attempts) {
    j["attempts"].push_back({{"start", stateJson(a.problem.start, s.grasps)},
                             {"goal", stateJson(a.problem.goal, s.grasps)},
                             {"solved", a.plan.solved},
                             {"failure", a.plan.failure},
                             {"planning_time_s", a.plan.planning_time},
                             {"iterations", a.plan.iterations}});
  }
  j["states"] = nlohmann::json::array();
  j["primitives"] = nlohmann::json::array();

  if (solved) {
    const planning::HybridPath& path = attempts.back().plan.path;
    std::printf("plan: %zu states, %d handoffs; planning %.1f ms, %ld iterations (all attempts)\n",
                path.states.size(), path.handoffs(), 1e3 * planning_time, iterations);
    for (std::size_t i = 0; i < path.states.size(); ++i) {
      const auto& st = path.states[i];
      std::printf("  state %zu: PSM%d %s\n           %s\n", i, st.arm + 1,
                  grasp::describe(s.grasps[st.grasp]).c_str(), poseLine(st.needle).c_str());
      if (i < path.primitives.size()) {
        std::printf("    --%s-->\n", planning::toString(path.primitives[i]));
      }
      j["states"].push_back(stateJson(st, s.grasps));
    }
    for (const auto p : path.primitives) j["primitives"].push_back(planning::toString(p));
  } else {
    std::printf("no plan (planning %.1f ms, %ld iterations): the trial would end as E\n",
                1e3 * planning_time, iterations);
  }
  if (!o.json.empty()) {
    writeJson(o.json, j);
    std::printf("wrote %s\n", o.json.c_str());
  }
  if (!o.render_dir.empty() && solved) {
    renderStates(o.render_dir, o.camera, attempts.back().plan.path, s,
                 runner::closureSettingsFor(c.grasp));
  }
}

}  // namespace

void addPlanCommand(CLI::App& app, const execution::ExecutorRegistry& registry) {
  auto* cmd = app.add_subcommand(
      "plan", "Print (and optionally render) the regrasp problem and plan of a trial seed");
  auto o = std::make_shared<PlanOptions>();
  auto* file = cmd->add_option("--experiment,--experiment-file,--file,-f", o->file,
                               "Experiment YAML (default: built-in defaults)");
  cmd->add_option("--name", o->name, "Experiment name within a list file")->needs(file);
  cmd->add_option("--condition", o->condition, "Condition index")->capture_default_str();
  auto* seed = cmd->add_option("--trial-seed", o->seed,
                               "Trial seed, as `needlebench trial` prints it (run and trial take "
                               "the master seed as --seed)");
  cmd->add_option("--trial", o->trial, "Trial index: seed from the file's master seed instead")
      ->excludes(seed);
  cmd->add_option("--json", o->json, "Write problem, states and primitives as JSON");
  cmd->add_option("--render", o->render_dir, "Write one PNG per plan state into this directory");
  cmd->add_option("--camera", o->camera, "Camera for --render")->capture_default_str();
  cmd->callback([o, &registry] { planCommand(*o, registry); });
}

}  // namespace needlebench::cli
