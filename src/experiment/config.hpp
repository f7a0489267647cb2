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
//     youngs_modulus_gpa: GPa (200) > 0    steel; the chain's joints get E*I/L (sim/physics.hpp)
//   grasp:                              closure, hold and jaw (sim/physics.hpp for the sources)
//     squeeze: N (10) 0.1..50           jaw force on the wire at 4 mm from the jaw tip
//     friction: (0.5) 0.05..2           wire on the jaw insert
//     min_normal_force: N (0.5) > 0     on each blade, for a closure to hold the wire
//     close_command: rad (-0.2) -0.7..0 jaw target while squeezing
//     open_command: rad (0.6) 0.1..1.396
//     close_time: s (0.3) > 0           longest closure (it ends when the jaws stop)
//     open_time: s (0.15) > 0
//     jaw_still_angle: rad (0.0002) > 0 the jaw-stop rule that ends a closure: the jaw angle
//     jaw_still_time: s (0.02) > 0        within jaw_still_angle of one reading this long
//     slip_position: m (0.001) > 0      a grasp point moving more in the jaws is I
//     slip_rotation: rad (0.1) > 0      a needle turning more in the jaws is I
//     drop_time: s (0.02) > 0           held by no arm this long is D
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
//   executor:                          the executor, by registry name (execution/registry.hpp);
//                                       each type takes its own keys, checked as strictly. The
//                                       built-ins (open_loop, lpc, global_replan) take these:
//     type: open_loop | lpc | global_replan | ... (lpc)
//     privileged: bool (false)          the executor may read the simulation's truth (the true
//                                       needle pose, what touches it): no real robot can; the
//                                       summary flags the condition
//     epsilon_position: m (0.001) > 0
//     epsilon_rotation: rad (0.02) > 0
//     same_rs_rotation: rad (0.02) > 0  SameRS tolerance of the revolute joints
//     same_rs_insertion: m (0.001) > 0  SameRS tolerance of the insertion joint
//     step_length: m (0.01) > 0
//     step_rotation: rad (0.25) > 0
//     max_iterations: int (50) 1..1000
//   simulation:                         the physics engine (changing it changes the physics)
//     timestep: s (0.001) 0.0001..0.002
//     solver_iterations: int (100) 1..1000
//     solver_tolerance: (1e-8) > 0
//   motion:                             speeds the arms move at (dVRK-realistic defaults)
//     linear_speed: m/s (0.04) 0.001..0.2      tool tip (or needle, in transfers)
//     angular_speed: rad/s (1.0) 0.01..5
//     outer_joint_speed: rad/s (1.0) 0.01..5   outer yaw and pitch in joint moves
//     insertion_speed: m/s (0.16) 0.001..0.5
//     wrist_joint_speed: rad/s (3.0) 0.01..10
//     settle_time: s (0.01) 0..1               held at the end of each trajectory
//   calibration:                        per-trial error of the true arms, from the trial's stream
//     sigma_base_rotation: rad (0) 0..0.2     each arm's base: Gaussian angle, random axis
//     sigma_base_translation: m (0) 0..0.02   each arm's base: Gaussian per axis
//     sigma_joint_offset: [6 numbers] ([0,0,0,0,0,0])  per joint, rad (insertion: m), <= 0.2
//   perturbation:
//     mode: injected | physical (injected)  physical: nothing is injected, releases are logged
//     hold: contact | attach (contact)  how the receiving jaws keep the perturbed pose:
//                                       contact: by the pads, the axis drawn among those the
//                                       grasp holds (weights renormalised), the full angle;
//                                       attach: the paper's simulator: all three axes, the
//                                       needle attached to the jaws until they next open
//     enabled: bool (true)
//     magnitude: rad (0.2) 0..1.5
//     jitter: rad (0.01) 0..0.5         angle = sign * (magnitude + U(-jitter, jitter))
//     p_normal: (0.5) 0..1              axis Z_p
//     p_radial: (0.25) 0..1             axis R_p
//     p_tangent: (0.25) 0..1            axis T_p; the three must sum to 1
//   tracker:
//     type: gaussian | stereo | fused (gaussian)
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
//     fused only (the stereo keys too): the held needle's grasp offset carried by the kinematics
//     min_confidence: (0.3) 0.01..1      fits below are not used
//     max_sigma_position: m (0.008) 0.0001..0.05, max_sigma_rotation: rad (0.3) 0.001..1.5
//                                       lost beyond these (reported 1-sigma)
//     process_sigma_position: m (0.0003) 0..0.01, process_sigma_rotation: rad (0.02) 0..0.5
//                                       added at every look
//     handoff_sigma_rotation: rad (0.2) 0..1.5   added at a handoff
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
//   conditions: list of 1..100 (required unless grid is given)
//     - label: string (required)
//       needle, grasp, grasp_set, planner, executor, simulation, motion, calibration,
//       perturbation, tracker, tolerance:
//             partial overrides of the experiment-level sections, same keys and checks
//       paper:                          the paper's figures, for the side-by-side columns
//         successes: int (required) 0..trials
//         trials: int >= 1 (the experiment's trials)
//         failures: {F, I, M, D, T, E: int >= 0} sum <= trials - successes
//   grid:                               instead of conditions (not with it): the Cartesian
//     section.key: [value, ...]         product of the lists, first key varying slowest, at most
//                                       100 cells. section.key is a key a condition may
//                                       override (e.g. perturbation.magnitude); each value is
//                                       checked as that key written in a condition. Cell labels
//                                       read "perturbation.magnitude=0.2, tracker.sigma_depth=0".
//   paper_points:                       with grid only: the paper's figures at some cells
//     - at: {section.key: value, ...}   one value of every grid key (required)
//       successes, trials, failures:    as a condition's paper
//
// A list file holds only `include: [file, ...]` (paths relative to the list file).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "execution/parameters.hpp"
#include "uncertainty/perturbation.hpp"

namespace needlebench::execution {
class ExecutorRegistry;
}  // namespace needlebench::execution

namespace needlebench::experiment {

struct NeedleConfig {
  double radius = 0.0125;                   // m
  double arc_rad = 3.14159265358979323846;  // rad (file: arc_deg)
  double wire_diameter = 0.0008;            // m
  int segments = 10;                        // rigid segments of the elastic chain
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
  bool any() const {
    bool joints = false;
    for (double s : sigma_joint_offset) joints = joints || s > 0;
    return sigma_base_rotation > 0 || sigma_base_translation > 0 || joints;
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

// The executor by registry name (execution/registry.hpp) and its parameters: every parameter
// its type declares, checked, defaults filled in.
struct ExecutorConfig {
  ExecutorConfig();  // lpc with its defaults
  std::string type = "lpc";
  execution::ExecutorParameters parameters;
  bool privileged = false;  // ExecutionContext's privileged calls answer (execution/executor.hpp)
};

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
  PlannerConfig planner;
  ExecutorConfig executor;
  SimulationConfig simulation;
  MotionConfig motion;
  CalibrationConfig calibration;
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

}  // namespace needlebench::experiment
