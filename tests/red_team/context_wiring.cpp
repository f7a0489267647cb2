// expect: is private within this context
// Route: reach the context's wiring member.
#include "execution/executor.hpp"

const void* peek(needlebench::execution::ExecutionContext& ctx) { return &ctx.wiring_; }
