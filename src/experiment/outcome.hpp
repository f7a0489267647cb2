// What one trial ends with. Produced by the trial (physics + algorithms), consumed by the batch
// runner and the reports. Nothing here computes an outcome; it only names and records it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace needlebench::experiment {

// Success, or exactly one failure class (design card, "Trial outcome").
enum class Outcome {
  kSuccess,
  kCorrectionFailed,  // F: the executor's correction (LPC / replanning) reported failure
  kInsecureGrasp,     // I: a closure held the wire by friction only (too near a jaw or needle end)
  kMissedGrasp,       // M: a closure found no wire between the pads
  kDropped,           // D: the needle left the grippers
  kOutOfTolerance,    // T: finished, but the needle pose or grasp is outside the tolerances
  kSimulationError,   // E: MuJoCo warning or instability, or planning produced no plan
};

// One-letter code used in tables: "S", "F", "I", "M", "D", "T", "E".
char outcomeCode(Outcome outcome);
std::optional<Outcome> outcomeFromCode(char code);
const char* outcomeName(Outcome outcome);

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
};

}  // namespace needlebench::experiment
