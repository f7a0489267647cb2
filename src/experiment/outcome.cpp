#include "experiment/outcome.hpp"

namespace needlebench::experiment {

char outcomeCode(Outcome outcome) {
  switch (outcome) {
    case Outcome::kSuccess:
      return 'S';
    case Outcome::kCorrectionFailed:
      return 'F';
    case Outcome::kInsecureGrasp:
      return 'I';
    case Outcome::kMissedGrasp:
      return 'M';
    case Outcome::kDropped:
      return 'D';
    case Outcome::kOutOfTolerance:
      return 'T';
    case Outcome::kSimulationError:
      return 'E';
  }
  return 'E';
}

std::optional<Outcome> outcomeFromCode(char code) {
  for (Outcome o : {Outcome::kSuccess, Outcome::kCorrectionFailed, Outcome::kInsecureGrasp,
                    Outcome::kMissedGrasp, Outcome::kDropped, Outcome::kOutOfTolerance,
                    Outcome::kSimulationError}) {
    if (outcomeCode(o) == code) return o;
  }
  return std::nullopt;
}

const char* outcomeName(Outcome outcome) {
  switch (outcome) {
    case Outcome::kSuccess:
      return "success";
    case Outcome::kCorrectionFailed:
      return "correction failed";
    case Outcome::kInsecureGrasp:
      return "insecure grasp";
    case Outcome::kMissedGrasp:
      return "missed grasp";
    case Outcome::kDropped:
      return "dropped";
    case Outcome::kOutOfTolerance:
      return "out of tolerance";
    case Outcome::kSimulationError:
      return "simulation error";
  }
  return "simulation error";
}

}  // namespace needlebench::experiment
