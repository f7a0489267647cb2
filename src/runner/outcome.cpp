#include "runner/outcome.hpp"

#include <cstdio>

namespace needlebench::runner {

Outcome classifyFinished(const FinalState& s, double tol_p, double tol_r, std::string* why) {
  auto say = [why](const std::string& text) {
    if (why) *why = text;
  };
  if (!s.goal_arm_holds && !s.other_arm_holds) {
    say("needle dropped: no jaw holds it at the end");
    return Outcome::kDropped;
  }
  if (!s.goal_arm_holds || s.other_arm_holds) {
    say("goal arm does not hold the needle alone");
    return Outcome::kOutOfTolerance;
  }
  if (s.needle_position_error > tol_p || s.needle_rotation_error > tol_r ||
      s.grasp_position_error > tol_p || s.grasp_rotation_error > tol_r) {
    char buf[200];
    std::snprintf(buf, sizeof(buf),
                  "needle %.2f mm / %.3f rad, grasp %.2f mm / %.3f rad from the goal",
                  1e3 * s.needle_position_error, s.needle_rotation_error,
                  1e3 * s.grasp_position_error, s.grasp_rotation_error);
    say(buf);
    return Outcome::kOutOfTolerance;
  }
  say("");
  return Outcome::kSuccess;
}

std::optional<Outcome> classifyRun(ExecutorEnd end, std::optional<Outcome> physics_event,
                                   bool* claimed_without_event) {
  if (claimed_without_event) *claimed_without_event = false;
  if (physics_event) return physics_event;
  switch (end) {
    case ExecutorEnd::kCompleted:
      return std::nullopt;
    case ExecutorEnd::kClaimedEvent:
      if (claimed_without_event) *claimed_without_event = true;
      return Outcome::kCorrectionFailed;
    case ExecutorEnd::kGaveUp:
      return Outcome::kCorrectionFailed;
  }
  return Outcome::kCorrectionFailed;
}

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

}  // namespace needlebench::runner
