// Experiment files: the strict YAML loader and the resolved, SI-unit configuration every trial
// receives. Nothing here runs a trial.
//
// Schema of an experiment file (every key optional unless marked "required"; defaults in
// parentheses; ranges are checked and a value outside them is an error). Units in the file are
// those named by the key (deg, mm) or SI; the loader converts to SI (rad, m) and the structs
// below hold SI values only.
//
//   name: string (required)             directory name of the results, [A-Za-z0-9_.-]+
//   title: string ("" -> name)          table caption
//   master_seed: uint64 (2020)          seed of (condition k, trial i) = trialSeed(master, k, i)
//   trials: int 1..100000 (20)          trials per condition
//   needle:
//     radius: m (0.0125) 0.004..0.03
//     arc_deg: deg (180) 90..300
//     wire_diameter: m (0.0008) 0.0002..0.002
//     segments: int (10) 4..64
//     bend_stiffness: N·m/rad (0.05) > 0
//     bend_damping: N·m·s/rad (2e-4) >= 0
//   grasp_set:                          D_grasp, the discrete grid of grasps (lists non-empty)
//     depth_mm: [mm] ([4]) each 0..5
//     tilt_deg: [deg] ([-30, 0, 30]) each -90..90
//     roll_deg: [deg] ([0, 90, 180, 270]) each 0..360
//     arc_deg: [deg] ([30, 50, 70, 90, 110, 130, 150]) each 0..needle.arc_deg
//   planner:
//     time_limit: s (10.0) > 0, a safety net: a plan cut by it is not reproducible
//     max_iterations: int (3000) 10..1e7, the planning budget (reproducible)
//     range: m (0.01) > 0               object-transfer step
//     handoff_probability: (0.3) 0..1
//     simplify: bool (true)
//     workspace_half_extent: m (0.03) > 0
//   executor:
//     type: open_loop | lpc | global_replan (lpc)
//     epsilon_position: m (0.001) > 0
//     epsilon_rotation: rad (0.02) > 0
//     step_length: m (0.01) > 0
//     step_rotation: rad (0.25) > 0
//     max_iterations: int (50) 1..1000
//   perturbation:
//     enabled: bool (true)
//     magnitude: rad (0.2) 0..1.5
//     jitter: rad (0.01) 0..0.5         angle = sign * (magnitude + U(-jitter, jitter))
//     p_normal: (0.5) 0..1              axis Z_p
//     p_radial: (0.25) 0..1             axis R_p
//     p_tangent: (0.25) 0..1            axis T_p; the three must sum to 1
//   tracker:
//     type: gaussian | stereo (gaussian)
//     sigma_rotation: rad (0) 0..0.5    gaussian only
//     sigma_depth: m (0) 0..0.02        gaussian only, along the camera's depth axis
//     sigma_lateral: m (0) 0..0.02      gaussian only, perpendicular to it
//     width: px (640) 64..1280, height: px (480) 48..1024      stereo only, from here on
//     image_noise: grey levels (0) 0..64
//     blur: px (0) 0..10
//     specular: (unset: the scene's) 0..1, shininess: (0.8) 0..1
//     hand_eye_rotation: rad (0) 0..0.2, hand_eye_translation: m (0) 0..0.02
//     mask_instruments: bool (true)
//     particles: int (24) 1..4096
//     lost_below: (0.5) 0..1
//     retries: int (3) 0..100, retry_wait: s (0.05) 0..10
//     A key of the other type in the same mapping as `type` is an error; inherited ones are
//     ignored.
//   tolerance:
//     position: m (0.002) > 0
//     rotation: rad (0.1) > 0
//   report:
//     column: string ("Condition")     label of the varied quantity, e.g. "Pert. (rad)"
//     control:                          external control row for the %-points column
//       label: string (required)
//       successes: int >= 0 (required)
//       trials: int >= 1 (required), successes <= trials
//       experiment: string (optional)   if that experiment's results are in the same run
//       condition: int >= 0 (0)         directory, its measured row is used instead
//     control_condition: int            index into conditions (exclusive with control)
//   conditions: list of 1..100 (required)
//     - label: string (required)
//       needle, grasp_set, planner, executor, perturbation, tracker, tolerance:
//             partial overrides of the experiment-level sections, same keys and checks
//       paper:                          the paper's figures, for the side-by-side columns
//         successes: int (required) 0..trials
//         trials: int >= 1 (the experiment's trials)
//         failures: {F, I, M, D, T, E: int >= 0} sum <= trials - successes
//
// A list file holds only `include: [file, ...]` (paths relative to the list file).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace needlebench::experiment {

struct NeedleConfig {
  double radius = 0.0125;                   // m
  double arc_rad = 3.14159265358979323846;  // rad (file: arc_deg)
  double wire_diameter = 0.0008;            // m
  int segments = 10;                        // capsules of the elastic chain
  double bend_stiffness = 0.05;             // N·m/rad per joint
  double bend_damping = 2e-4;               // N·m·s/rad per joint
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

struct PlannerConfig {
  // The budget is counted in iterations, so that a plan does not depend on the machine's load;
  // the time limit only stops a runaway search (measured: median 144, max 982 iterations).
  double time_limit = 10.0;  // s
  int max_iterations = 3000;
  double range = 0.01;                  // m, object-transfer step
  double handoff_probability = 0.3;     // chance a sampled motion is a handoff
  bool simplify = true;                 // shortcut the solution path
  double workspace_half_extent = 0.03;  // m, needle positions sampled in a cube of this half-size
};

enum class ExecutorType { kOpenLoop, kLpc, kGlobalReplan };
const char* executorTypeName(ExecutorType type);  // "open_loop", "lpc", "global_replan"

struct ExecutorConfig {
  ExecutorType type = ExecutorType::kLpc;
  double epsilon_position = 0.001;  // m, "same pose" threshold of LPC
  double epsilon_rotation = 0.02;   // rad
  double step_length = 0.01;        // m, Cartesian progress per correction step
  double step_rotation = 0.25;      // rad
  int max_iterations = 50;
};

struct PerturbationConfig {
  bool enabled = true;
  double magnitude = 0.2;   // rad
  double jitter = 0.01;     // rad, half-width of the uniform jitter
  double p_normal = 0.5;    // axis Z_p
  double p_radial = 0.25;   // axis R_p
  double p_tangent = 0.25;  // axis T_p
};

enum class TrackerType { kGaussian, kStereo };
const char* trackerTypeName(TrackerType type);  // "gaussian", "stereo"

struct TrackerConfig {
  // gaussian: the truth plus noise (the paper's tracker); stereo: renders the endoscope pair and
  // fits the needle to the images (execution::StereoTracker).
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
  GraspSetConfig grasp_set;
  PlannerConfig planner;
  ExecutorConfig executor;
  PerturbationConfig perturbation;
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

struct ExperimentConfig {
  std::string source;  // the file it came from
  std::string name;
  std::string title;
  std::uint64_t master_seed = 2020;
  int trials = 20;
  ReportConfig report;
  std::vector<ResolvedCondition> conditions;
};

inline constexpr int kMaxTrials = 100000;
inline constexpr int kMaxConditions = 100;

// Loads one experiment file strictly. Throws util::InputError "FILE:LINE:COL: key 'a.b': ..." on
// an unknown key, wrong type or out-of-range value, "FILE:LINE:COL: YAML syntax error: ..." on
// malformed YAML and "FILE: cannot open" on a missing file.
ExperimentConfig loadExperiment(const std::string& path);

// Loads a list file (`include: [...]`, relative paths) or a plain experiment file (a list of one).
// Experiment names must be unique within the list.
std::vector<ExperimentConfig> loadExperimentList(const std::string& path);

// Command-line overrides (--trials N, --seed S). Throw util::InputError when out of range.
void applyTrialsOverride(ExperimentConfig& config, int trials);
void applySeedOverride(ExperimentConfig& config, std::uint64_t master_seed);
void applyOverrides(ExperimentConfig& config, std::optional<int> trials,
                    std::optional<std::uint64_t> master_seed);

}  // namespace needlebench::experiment
