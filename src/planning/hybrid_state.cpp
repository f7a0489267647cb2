#include "planning/hybrid_state.hpp"

#include <algorithm>

namespace needlebench::planning {

const char* toString(Primitive p) { return p == Primitive::kTransfer ? "transfer" : "handoff"; }

int HybridPath::handoffs() const {
  return static_cast<int>(std::count(primitives.begin(), primitives.end(), Primitive::kHandoff));
}

}  // namespace needlebench::planning
