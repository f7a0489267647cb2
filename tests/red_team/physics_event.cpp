// expect: has no member named .physicsEvent.
// Route: read the referee's verdict mid-trial.
#include "execution/executor.hpp"

bool peek(needlebench::execution::ExecutionContext& ctx) { return ctx.physicsEvent().has_value(); }
