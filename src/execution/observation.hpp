// Observing through a tracker that can lose the needle: when the track is lost, wait a little
// (the world keeps stepping, e.g. an instrument moves out of the way or the needle settles) and
// look again, at most a given number of times; then give up with the tracker's reason, which
// the executor reports as a failed correction (F).
#pragma once

#include <functional>
#include <stdexcept>
#include <string>

#include "execution/executor.hpp"
#include "vision/tracker.hpp"

namespace needlebench::referee {
class EventLog;  // referee/event_log.hpp
}  // namespace needlebench::referee

namespace needlebench::execution {

struct RetriedObservation {
  vision::NeedleObservation observation;  // the last one; observation.lost: every attempt was lost
  int attempts = 1;                       // observations made
};

// Advances the world by the given number of physics steps (e.g. sim::World::step).
using WaitSteps = std::function<void(int steps)>;

// Observes; while lost and retries remain, logs the loss (when `log` is given), waits and
// observes again. The hint is passed on unchanged.
RetriedObservation observeWithRetries(vision::NeedleTracker& tracker,
                                      const vision::SensorView& view,
                                      const vision::TrackingHint& hint, const RetryPolicy& policy,
                                      const WaitSteps& wait, referee::EventLog* log = nullptr);

// The retries of observeWithRetries after an observation already made (`retried`, updated):
// while lost, up to policy.retries more looks, each after a wait.
void retryWhileLost(vision::NeedleTracker& tracker, const vision::SensorView& view,
                    const vision::TrackingHint& hint, const RetryPolicy& policy,
                    const WaitSteps& wait, referee::EventLog* log, RetriedObservation& retried);

// "needle tracking lost after 4 observations: <the tracker's reason>", for the failure detail.
std::string lostTrackReason(const RetriedObservation& retried);

// Thrown by an executor's observation when every attempt was lost: the trial ends as a failed
// correction (F) with this reason, which is also in the event log.
class TrackingLost : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace needlebench::execution
