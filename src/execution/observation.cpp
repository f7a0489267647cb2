#include "execution/observation.hpp"

#include <stdexcept>

namespace needlebench::execution {

RetriedObservation observeWithRetries(vision::NeedleTracker& tracker, const sim::World& world,
                                      const vision::TrackingHint& hint, const RetryPolicy& policy,
                                      const WaitSteps& wait, EventLog* log) {
  if (policy.retries < 0 || policy.wait_steps < 0) {
    throw std::invalid_argument("RetryPolicy: retries and wait_steps must be >= 0");
  }
  RetriedObservation r;
  r.observation = tracker.track(world, hint);
  while (r.observation.lost && r.attempts <= policy.retries) {
    if (log != nullptr) {
      log->add(world, "observe: track lost (" + r.observation.why + "); waiting " +
                          std::to_string(policy.wait_steps) + " steps, retry " +
                          std::to_string(r.attempts) + "/" + std::to_string(policy.retries));
    }
    if (wait && policy.wait_steps > 0) wait(policy.wait_steps);
    r.observation = tracker.track(world, hint);
    ++r.attempts;
  }
  return r;
}

std::string lostTrackReason(const RetriedObservation& retried) {
  return "needle tracking lost after " + std::to_string(retried.attempts) + " observation" +
         (retried.attempts == 1 ? "" : "s") + ": " + retried.observation.why;
}

}  // namespace needlebench::execution
