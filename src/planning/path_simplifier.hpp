// Shortening hybrid paths without changing what their primitives mean.
#pragma once

#include "planning/hybrid_state.hpp"

namespace needlebench::planning {

// Shortens a path where the world allows, deterministically (no random draws):
//  - transfer shortcuts: from each state, jump to the furthest later state with the same arm and
//    grasp that one transfer reaches, or that repeats it exactly (merges consecutive transfers,
//    drops handoff detours that come back to the same grasp);
//  - handoff shortcuts: a stretch between different arms that takes three or more handoffs
//    becomes one handoff plus one transfer (handoff at its first pose, or at its last).
// Neither ever adds a handoff; every new edge is checked with the world. Expects a path that
// passes pathValid(); start and goal stay bit-for-bit.
HybridPath simplifyPath(const HybridPath& path, const HybridValidity& validity);

// Every state valid, primitives.size() == states.size() - 1, and each edge exactly its primitive
// and admitted by the world (validPrimitive).
bool pathValid(const HybridPath& path, const HybridValidity& validity);

}  // namespace needlebench::planning
