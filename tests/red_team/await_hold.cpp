// expect: has no member named .awaitHold.
// Route: run the runner's end-of-trial drop window itself.
#include "execution/executor.hpp"

void peek(needlebench::execution::ExecutionContext& ctx) { ctx.awaitHold(); }
