#include "execution/observation.hpp"

#include "referee/event_log.hpp"

#include <stdexcept>

namespace needlebench::execution {
namespace {

void requireValid(const RetryPolicy& policy) {
  if (policy.retries < 0 || policy.wait_steps < 0) {
    throw std::invalid_argument("RetryPolicy: retries and wait_steps must be >= 0");
  }
}

}  // namespace

RetriedObservation observeWithRetries(vision::NeedleTracker& tracker,
                                      const vision::SensorView& view,
                                      const vision::TrackingHint& hint, const RetryPolicy& policy,
                                      const WaitSteps& wait, referee::EventLog* log) {
  requireValid(policy);
  RetriedObservation r;
  r.observation = tracker.track(view, hint);
  retryWhileLost(tracker, view, hint, policy, wait, log, r);
  return r;
}

void retryWhileLost(vision::NeedleTracker& tracker, const vision::SensorView& view,
                    const vision::TrackingHint& hint, const RetryPolicy& policy,
                    const WaitSteps& wait, referee::EventLog* log, RetriedObservation& r) {
  requireValid(policy);
  for (int retry = 1; r.observation.lost && retry <= policy.retries; ++retry) {
    if (log != nullptr) {
      log->add(view.time(), "observe: track lost (" + r.observation.why + "); waiting " +
                                std::to_string(policy.wait_steps) + " steps, retry " +
                                std::to_string(retry) + "/" + std::to_string(policy.retries));
    }
    if (wait && policy.wait_steps > 0) wait(policy.wait_steps);
    r.observation = tracker.track(view, hint);
    ++r.attempts;
  }
}

std::string lostTrackReason(const RetriedObservation& retried) {
  return "needle tracking lost after " + std::to_string(retried.attempts) + " observation" +
         (retried.attempts == 1 ? "" : "s") + ": " + retried.observation.why;
}

}  // namespace needlebench::execution
