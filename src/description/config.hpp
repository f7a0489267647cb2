// Experiment files: the resolved, SI-unit configuration every trial receives, and the loader's
// entry points. Nothing here runs a trial.
//
// The keys of an experiment file, with their types, units, defaults and ranges, are described
// once, in the schema (description/schema.hpp, the table in schema_table.cpp);
// experiments/README.md shows it (`needlebench schema --markdown`). Units in the file are those
// named by the key (deg, mm) or SI; the loader converts to SI (rad, m) and the structs below hold
// SI values only. Their fields' initialisers are the defaults of the keys.
//
// The loader, by job: the strict YAML reader (yaml_reader.hpp), the condition sections and
// their cross-key checks (schema.hpp), the document around them (config.cpp, document.hpp),
// grids (grid.hpp), list files (experiment_list.cpp) and command-line overrides (overrides.cpp).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "execution/parameters.hpp"
#include "planning/planner_config.hpp"
#include "sim/scene.hpp"
#include "uncertainty/perturbation.hpp"

namespace needlebench::execution {
class ExecutorRegistry;
}  // namespace needlebench::execution

namespace needlebench::description {

struct NeedleConfig {
  double radius = 0.0125;                   // m
  double arc_rad = 3.14159265358979323846;  // rad (file: arc_deg)
  double wire_diameter = 0.0008;            // m
  int segments = 5;                         // rigid segments of the elastic chain (sim/physics.hpp)
  double youngs_modulus = 200e9;            // Pa (file: youngs_modulus_gpa)
  bool operator==(const NeedleConfig& o) const {
    return radius == o.radius && arc_rad == o.arc_rad && wire_diameter == o.wire_diameter &&
           segments == o.segments && youngs_modulus == o.youngs_modulus;
  }
};

// Jaw physics (they change the compiled scene), the closure's commands and thresholds, and the
// slip tolerance of the hold rules.
struct GraspConfig {
  double squeeze = 10.0;          // N
  double friction = 0.5;          // Coulomb
  double min_normal_force = 0.5;  // N
  double close_command = -0.2;    // rad
  double open_command = 0.6;      // rad
  double close_time = 0.3;        // s
  double open_time = 0.15;        // s
  double jaw_still_angle = 2e-4;  // rad
  double jaw_still_time = 0.02;   // s
  double slip_position = 0.001;   // m
  double slip_rotation = 0.1;     // rad
  double drop_time = 0.02;        // s
};

struct SimulationConfig {
  double timestep = 1e-3;  // s
  int solver_iterations = 100;
  double solver_tolerance = 1e-8;
  bool operator==(const SimulationConfig& o) const {
    return timestep == o.timestep && solver_iterations == o.solver_iterations &&
           solver_tolerance == o.solver_tolerance;
  }
};

struct MotionConfig {
  double linear_speed = 0.04;      // m/s
  double angular_speed = 1.0;      // rad/s
  double outer_joint_speed = 1.0;  // rad/s
  double insertion_speed = 0.16;   // m/s
  double wrist_joint_speed = 3.0;  // rad/s
  double settle_time = 0.01;       // s
  bool operator==(const MotionConfig& o) const {
    return linear_speed == o.linear_speed && angular_speed == o.angular_speed &&
           outer_joint_speed == o.outer_joint_speed && insertion_speed == o.insertion_speed &&
           wrist_joint_speed == o.wrist_joint_speed && settle_time == o.settle_time;
  }
};

// Calibration and kinematic error of the true arms (drawn per trial and arm).
struct CalibrationConfig {
  double sigma_base_rotation = 0;              // rad
  double sigma_base_translation = 0;           // m
  std::array<double, 6> sigma_joint_offset{};  // rad (insertion: m)
  // Multiplies every sigma above: a sweep of levels of one error pattern is one grid key.
  double scale = 1;
  bool any() const {
    bool joints = false;
    for (double s : sigma_joint_offset) joints = joints || s > 0;
    return scale > 0 && (sigma_base_rotation > 0 || sigma_base_translation > 0 || joints);
  }
};

constexpr double degToRad(double deg) { return deg * 3.14159265358979323846 / 180.0; }

// D_grasp: the Cartesian product of these lists.
struct GraspSetConfig {
  // Wire depth between the jaws, from the jaw tip (file: depth_mm).
  std::vector<double> depths_m{0.004};
  // Jaw tilt (file: tilt_deg).
  std::vector<double> tilts_rad{degToRad(-30), 0.0, degToRad(30)};
  // Roll of the gripper about the needle tangent (file: roll_deg).
  std::vector<double> rolls_rad{0.0, degToRad(90), degToRad(180), degToRad(270)};
  // Grasp point along the arc from the base (file: arc_deg).
  std::vector<double> arc_positions_rad{degToRad(30),  degToRad(50),  degToRad(70), degToRad(90),
                                        degToRad(110), degToRad(130), degToRad(150)};
};

// The planner's settings are the planner's own type (planning::PlannerConfig); an experiment
// file sets six of its fields (the `planner:` keys) and the rest keep the planner's defaults.
// Two defaults differ for experiment files: the budget is counted in iterations, 3,000
// (measured: median 144, max 982), so that a plan does not depend on the machine's load, and the
// time limit, 10 s, only stops a runaway search.
// The planner's own defaults (1 s, 200,000 iterations) bound a direct call in time instead, so
// that a plan made with them may depend on the machine's load.
inline planning::PlannerConfig experimentPlannerDefaults() {
  planning::PlannerConfig p;
  p.time_limit = 10.0;  // s
  p.max_iterations = 3000;
  return p;
}

// The executor by registry name (execution/registry.hpp) and its parameters: every parameter
// its type declares, checked, defaults filled in.
struct ExecutorConfig {
  ExecutorConfig();  // lpc with its defaults
  std::string type = "lpc";
  execution::ExecutorParameters parameters;
  bool privileged = false;  // ExecutionContext's privileged calls answer (execution/executor.hpp)
};
// Whether the executor re-observes (its `reobserve` key, the LPC executor's, is true).
bool reobserves(const ExecutorConfig& c);

enum class PerturbationMode { kInjected, kPhysical };

struct PerturbationConfig {
  PerturbationMode mode = PerturbationMode::kInjected;
  // How the receiving jaws keep an injected perturbation (uncertainty/perturbation.hpp).
  uncertainty::PerturbationHold hold = uncertainty::PerturbationHold::kContact;
  bool enabled = true;
  double magnitude = 0.2;   // rad
  double jitter = 0.01;     // rad, half-width of the uniform jitter
  double p_normal = 0.5;    // axis Z_p
  double p_radial = 0.25;   // axis R_p
  double p_tangent = 0.25;  // axis T_p
};

enum class TrackerType { kGaussian, kStereo, kFused };
const char* trackerTypeName(TrackerType type);  // "gaussian", "stereo", "fused"

struct TrackerConfig {
  // gaussian: the truth plus noise (the paper's tracker); stereo: renders the endoscope pair and
  // fits the needle to the images (vision::StereoTracker); fused: a held needle's grasp offset
  // carried by the joint readings and corrected by stereo looks (vision::FusedTracker).
  TrackerType type = TrackerType::kGaussian;
  // type gaussian only.
  double sigma_rotation = 0;  // rad, Gaussian angle about a random axis
  double sigma_depth = 0;     // m, along the camera's depth axis
  double sigma_lateral = 0;   // m, each of the two axes perpendicular to it
  // type stereo only.
  int width = 640;  // px, each view
  int height = 480;
  double image_noise = 0;  // grey levels (of 255), Gaussian per pixel and channel
  double blur = 0;         // px, sigma of a Gaussian blur
  // The needle's specular coefficient when rendered (polished steel); unset: the scene's.
  std::optional<double> specular;
  double shininess = 0.8;           // with specular
  double hand_eye_rotation = 0;     // rad, sigma of the camera-to-robot rotation error
  double hand_eye_translation = 0;  // m, sigma per axis of its translation error
  bool mask_instruments = true;     // blank the tools' wrists and jaws (from kinematics)
  int particles = 24;               // particle filter size
  double lost_below = 0.5;          // confidence under which the track is lost
  int retries = 3;                  // re-observations of a lost track before failing (F)
  double retry_wait = 0.05;         // s of simulated time between them
  // type fused only (with the stereo keys): vision::FusedTrackerSettings of the same names.
  double min_confidence = 0.3;
  double max_sigma_position = 0.008;       // m
  double max_sigma_rotation = 0.3;         // rad
  double process_sigma_position = 0.0003;  // m
  double process_sigma_rotation = 0.02;    // rad
  double handoff_sigma_rotation = 0.2;     // rad
  // Any type: localize both tools in the rendered endoscope images at every look and let the
  // executor move them through the corrected kinematics (vision/tool_localization.hpp).
  bool tools = false;
};

// What the endoscope looks at (sim::Background): visual only, so the physics and its
// fingerprint are those of the default scene; the stereo and fused trackers' images and the
// frame dumps see it.
struct SceneConfig {
  sim::Background background = sim::Background::kChecker;
  bool operator==(const SceneConfig& o) const { return background == o.background; }
};

struct ToleranceConfig {
  double position = 0.002;  // m
  double rotation = 0.1;    // rad
};

// Failure counts indexed by failure class in the order F, I, M, D, T, E.
inline constexpr std::array<char, 6> kFailureCodes{'F', 'I', 'M', 'D', 'T', 'E'};
using FailureCounts = std::array<int, 6>;

struct PaperFigures {
  int successes = 0;
  int trials = 0;
  FailureCounts failures{};  // only what the paper reports; may sum to less than trials - successes
};

// One condition with every section resolved (experiment level, then the condition's overrides).
// The sections of an experiment file a condition may override.
struct ConditionSettings {
  NeedleConfig needle;
  GraspConfig grasp;
  GraspSetConfig grasp_set;
  planning::PlannerConfig planner = experimentPlannerDefaults();
  ExecutorConfig executor;
  SimulationConfig simulation;
  MotionConfig motion;
  CalibrationConfig calibration;
  PerturbationConfig perturbation;
  SceneConfig scene;
  TrackerConfig tracker;
  ToleranceConfig tolerance;
};

struct ResolvedCondition : ConditionSettings {
  int index = 0;
  std::string label;
  std::optional<PaperFigures> paper;
};

struct ControlConfig {
  std::string label;
  int successes = 0;
  int trials = 0;
  // Measured control: condition `condition` of experiment `experiment` of the same run, used when
  // its results exist; `successes`/`trials` are the fallback (the paper's figures).
  std::optional<std::string> experiment;
  int condition = 0;
};

struct ReportConfig {
  std::string column = "Condition";
  std::optional<ControlConfig> control;
  std::optional<int> control_condition;
};

// One axis of a `grid:`: the overridden key and its values as written in the file.
struct GridAxis {
  std::string key;  // section.key, e.g. "perturbation.magnitude"
  std::vector<std::string> values;
};

struct ExperimentConfig {
  std::string source;       // the file it came from
  std::string source_text;  // its content, so that a shard manifest can carry it
  std::string name;
  std::string title;
  std::uint64_t master_seed = 2020;
  int trials = 20;
  ReportConfig report;
  std::vector<ResolvedCondition> conditions;
  // Set when the conditions were generated from `grid:`; condition k is the cell whose index
  // along axis a is (k / product of the later axes' sizes) % grid[a].values.size().
  std::vector<GridAxis> grid;
};

inline constexpr int kMaxTrials = 100000;
inline constexpr int kMaxConditions = 100;

// Loading takes the executor registry that names the executor types and their keys; the
// overloads without one use the built-ins (ExecutorRegistry::builtins()).
//
// Loads one experiment file strictly. Throws util::InputError "FILE:LINE:COL: key 'a.b': ..." on
// an unknown key, wrong type or out-of-range value, "FILE:LINE:COL: YAML syntax error: ..." on
// malformed YAML and "FILE: cannot open" on a missing file.
ExperimentConfig loadExperiment(const std::string& path);
ExperimentConfig loadExperiment(const std::string& path,
                                const execution::ExecutorRegistry& registry);

// Loads an experiment from `text`, read from `source` earlier (a shard manifest carries both);
// `source` names it in errors and summaries.
ExperimentConfig parseExperimentText(const std::string& source, const std::string& text);
ExperimentConfig parseExperimentText(const std::string& source, const std::string& text,
                                     const execution::ExecutorRegistry& registry);

// Loads a list file (`include: [...]`, relative paths) or a plain experiment file (a list of one).
// Experiment names must be unique within the list.
std::vector<ExperimentConfig> loadExperimentList(const std::string& path);
std::vector<ExperimentConfig> loadExperimentList(const std::string& path,
                                                 const execution::ExecutorRegistry& registry);

// `--set SECTION.KEY=VALUE`: one key of an overridable section (needle, grasp, simulation,
// motion, ...) set in every condition, VALUE read as YAML (a number, a list, a word) and checked
// exactly as the same key in a file. Throws util::InputError naming the assignment.
void applySetting(ExperimentConfig& config, const std::string& assignment);
void applySetting(ExperimentConfig& config, const std::string& assignment,
                  const execution::ExecutorRegistry& registry);

// Command-line overrides (--trials N, --seed S). Throw util::InputError when out of range.
void applyTrialsOverride(ExperimentConfig& config, int trials);
void applySeedOverride(ExperimentConfig& config, std::uint64_t master_seed);
void applyOverrides(ExperimentConfig& config, std::optional<int> trials,
                    std::optional<std::uint64_t> master_seed);

}  // namespace needlebench::description
