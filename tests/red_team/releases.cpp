// expect: has no member named .releases.
// Route: read the release records (the true needle motion, the drawn axis, the applied angle).
#include "execution/executor.hpp"

double peek(needlebench::execution::ExecutionContext& ctx) {
  return ctx.releases().back().perturbation.applied;
}
