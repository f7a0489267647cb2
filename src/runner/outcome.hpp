// What one trial ends with. Produced by the trial (physics + algorithms), consumed by the batch
// runner and the reports. The rules here only classify measurements the trial made; they are
// plain functions so that they can be tested without a simulation.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace needlebench::runner {

// Success, or exactly one failure class (design card, "Trial outcome").
enum class Outcome {
  kSuccess,
  kCorrectionFailed,  // F: the executor's correction (LPC / replanning) reported failure
  kInsecureGrasp,     // I: a grasp slipped in the jaws beyond the tolerance during a segment
  kMissedGrasp,       // M: a closure found no wire between the pads
  kDropped,           // D: the needle left the grippers
  kOutOfTolerance,    // T: finished, but the needle pose or grasp is outside the tolerances
  kSimulationError,   // E: MuJoCo warning or instability, or planning produced no plan
};

// The runner's reading of a trial whose executor ran the plan to its end, from the final
// physics state: S when the goal arm alone holds the needle and both the needle pose and the
// held grasp are within the tolerances; D when no arm holds it; T otherwise.
struct FinalState {
  bool goal_arm_holds = false;
  bool other_arm_holds = false;
  double needle_position_error = 0, needle_rotation_error = 0;  // m, rad against the goal
  double grasp_position_error = 0, grasp_rotation_error = 0;    // m, rad against the goal grasp
};
Outcome classifyFinished(const FinalState& state, double tolerance_position,
                         double tolerance_rotation, std::string* why = nullptr);

// How an executor's run() ended, as the runner reads its returned status.
enum class ExecutorEnd {
  kCompleted,    // it ran to its end
  kGaveUp,       // F: it reported why it gave up
  kClaimedEvent  // it returned I, M or D (a command's status passed on, or its own)
};
// The physics event the runner's watch recorded in the run (referee::PhysicsEvent), if any:
// I or D (a slip or drop stopped it), or M (a closure missed and none held after it).
// The class of a run before the final state is read: the recorded physics event's, whatever
// the executor returned; else F when it gave up or claimed an I, M or D the physics never
// recorded (`claimed_without_event` set); nullopt when it completed (classifyFinished decides).
std::optional<Outcome> classifyRun(ExecutorEnd end, std::optional<Outcome> physics_event,
                                   bool* claimed_without_event = nullptr);

// One-letter code used in tables: "S", "F", "I", "M", "D", "T", "E".
char outcomeCode(Outcome outcome);
std::optional<Outcome> outcomeFromCode(char code);
const char* outcomeName(Outcome outcome);

// A needle motion split on the needle's axes at the grasp point (grasp::AxisSplit): the rotation
// angle, the shares of its axis on Z_p / R_p / T_p (squared unit-axis components, summing to 1)
// and the grasp point's displacement.
struct AxisMotion {
  double angle = 0;  // rad
  double normal = 0, radial = 0, tangent = 0;
  double displacement = 0;  // m
};

// One handoff's closure and release (referee::ReleaseRecord), recorded at every handoff that
// reached its closure: the snap (how the needle moved in the receiving jaws across the release)
// and, beside it, the receiving closure's own re-orientation of the needle. At an injected
// release, also the perturbation: its axis, the drawn and the applied angle
// (motion::AppliedPerturbation).
struct ReleaseMotion {
  int handoff = 0;  // 1-based
  int arm = 0;      // receiving arm, 0-based
  bool injected = false;
  double angle = 0;  // rad, the snap
  double normal = 0, radial = 0, tangent = 0;
  double displacement = 0;   // m
  bool released = true;      // the giving jaws opened (false: the closure missed, no snap)
  std::string stopped;       // "" the handoff ran to its end; "I", "D", "M" or "E" what ended it
  AxisMotion closure;        // during the receiving closure, in the receiving jaw frame
  AxisMotion closure_world;  // the same closure's motion of the needle in the world
  // Injected releases only.
  std::string axis;        // "normal", "radial", "tangent" (Z_p, R_p, T_p)
  double drawn = 0;        // rad, magnitude
  double applied = 0;      // rad, magnitude
  double axis_tilt = 0;    // rad, the drawn axis out of the pad plane (hold contact)
  std::string stopped_by;  // the obstacle that stopped it ("" when free)
};

// A line of a trial's event log, as an E record keeps it.
struct TrialEvent {
  double time = 0;  // s of simulated time
  std::string text;
  bool truth = false;  // a referee line from the simulation's truth (not in trials.jsonl)
};

struct TrialRecord {
  int condition = 0;
  int trial = 0;
  std::uint64_t seed = 0;
  Outcome outcome = Outcome::kSimulationError;
  std::string detail;               // human-readable reason (first failure event)
  double final_position_error = 0;  // m, needle vs goal pose
  double final_rotation_error = 0;  // rad
  double grasp_position_error = 0;  // m, held grasp vs goal grasp
  double grasp_rotation_error = 0;  // rad
  int handoffs = 0;
  int perturbations = 0;
  int corrections = 0;
  double sim_time = 0;         // s of simulated time
  double wall_time = 0;        // s
  double planning_time = 0;    // s, initial plan
  double replanning_time = 0;  // s, corrections / global replanning
  // m: how far the true tool tips start from where the nominal kinematics put them (larger of
  // the two arms): what the calibration error of the trial amounts to.
  double calibration_tip_error = 0;
  // The tracker in the loop, measured by the runner against the truth: observations made
  // (lost ones included), lost ones, and the mean errors of the others (depth along the
  // endoscope's axis, lateral across it, rotation).
  int observations = 0;
  int lost_observations = 0;
  double tracking_depth_error = 0;     // m
  double tracking_lateral_error = 0;   // m
  double tracking_rotation_error = 0;  // rad
  // Re-observation (execution/reobserve.hpp), for a trial whose executor re-observes
  // (`executor: {reobserve: true}`; the three fields are in its trials.jsonl line only then):
  // motions made to turn the needle into view, their simulated time, and the looks that called
  // for one when no motion was predicted to show more or none was plannable.
  bool reobserving = false;
  int reobservations = 0;
  double reobservation_time = 0;  // s
  int reobservations_declined = 0;
  // Tool localization (`tracker: {tools: true}`; the fields are in its trials.jsonl line only
  // then): looks made, and the mean residual tool-tip error of the localized arms against the
  // truth, in the camera frame (runner/tracker_audit.hpp, ToolLookAudit).
  bool tool_localizing = false;
  int tool_looks = 0;
  double tool_tip_error = 0;  // m
  std::vector<ReleaseMotion> releases;
  // E from a simulation error (util::SimulationFault): its kind ("bad qacc", "mju_error",
  // "exception", "out of memory", ...), the DOF MuJoCo named and that DOF's joint (-1 and "" when
  // none), and the trial's event log up to it, MuJoCo's messages included. sim_time is the time
  // before MuJoCo reset the state. Empty for every other record.
  std::string error_kind;
  int error_dof = -1;
  std::string error_joint;
  std::vector<TrialEvent> events;
};

}  // namespace needlebench::runner
