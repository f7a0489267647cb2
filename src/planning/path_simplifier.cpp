#include "planning/path_simplifier.hpp"

#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include "planning/hybrid_space.hpp"

namespace needlebench::planning {

namespace {

bool sameKey(const HybridState& a, const HybridState& b) {
  return a.arm == b.arm && a.grasp == b.grasp;
}

bool identical(const HybridState& a, const HybridState& b) {
  return sameKey(a, b) && a.needle.matrix() == b.needle.matrix();
}

// From each state, jump to the furthest later state with the same arm and grasp that one
// transfer reaches, or that repeats it exactly.
std::vector<HybridState> shortcutTransfers(const std::vector<HybridState>& in,
                                           const HybridValidity& validity) {
  std::vector<HybridState> out{in.front()};
  size_t i = 0;
  while (i + 1 < in.size()) {
    size_t next = i + 1;
    bool repeat = false;  // in[next] is in[i] again: keep the copy already in `out`
    for (size_t j = in.size() - 1; j >= i + 2; --j) {
      if (!sameKey(in[i], in[j])) {
        continue;
      }
      if (identical(in[i], in[j])) {
        next = j;
        repeat = true;
        break;
      }
      if (validity.transferValid(in[i], in[j].needle)) {
        next = j;
        break;
      }
    }
    if (!repeat) {
      out.push_back(in[next]);
    }
    i = next;
  }
  return out;
}

// Replaces the first stretch found that takes three or more handoffs between different arms by
// one handoff and one transfer (handoff at the first pose, or at the last), if the world allows.
// Returns whether it changed `states`.
bool shortcutHandoffs(std::vector<HybridState>& states, const HybridValidity& validity) {
  const size_t n = states.size();
  std::vector<int> handoffs_before(n, 0);
  for (size_t k = 1; k < n; ++k) {
    handoffs_before[k] = handoffs_before[k - 1] + (sameKey(states[k - 1], states[k]) ? 0 : 1);
  }
  for (size_t i = 0; i + 1 < n; ++i) {
    for (size_t j = n - 1; j > i; --j) {
      const HybridState& a = states[i];
      const HybridState& b = states[j];
      if (a.arm == b.arm || handoffs_before[j] - handoffs_before[i] < 3) {
        continue;
      }
      std::vector<HybridState> middle;
      bool ok = false;
      // Hand off where the stretch starts, then move with the final grasp.
      const HybridState first{a.needle, b.arm, b.grasp};
      if (hybridStateValid(validity, first) && validity.handoffValid(a, b.arm, b.grasp)) {
        if (first.needle.matrix() == b.needle.matrix()) {
          ok = true;
        } else if (validity.transferValid(first, b.needle)) {
          middle.push_back(first);
          ok = true;
        }
      }
      // Or move with the first grasp, then hand off where the stretch ends (a different edge
      // only if the poses differ).
      const HybridState last{b.needle, a.arm, a.grasp};
      if (!ok && a.needle.matrix() != b.needle.matrix() && hybridStateValid(validity, last) &&
          validity.transferValid(a, b.needle) && validity.handoffValid(last, b.arm, b.grasp)) {
        middle.push_back(last);
        ok = true;
      }
      if (ok) {
        std::vector<HybridState> out(states.begin(), states.begin() + static_cast<long>(i) + 1);
        out.insert(out.end(), middle.begin(), middle.end());
        out.insert(out.end(), states.begin() + static_cast<long>(j), states.end());
        states = std::move(out);
        return true;
      }
    }
  }
  return false;
}

}  // namespace

HybridPath simplifyPath(const HybridPath& path, const HybridValidity& validity) {
  if (path.states.size() < 3) {
    return path;
  }
  std::vector<HybridState> states = shortcutTransfers(path.states, validity);
  // Each handoff shortcut removes at least two handoffs, so this ends.
  while (shortcutHandoffs(states, validity)) {
    states = shortcutTransfers(states, validity);
  }
  HybridPath out;
  out.states = std::move(states);
  for (size_t k = 0; k + 1 < out.states.size(); ++k) {
    const std::optional<Primitive> kind = primitiveKind(out.states[k], out.states[k + 1]);
    if (!kind) {
      throw std::logic_error("simplifyPath: input edge is not a primitive");
    }
    out.primitives.push_back(*kind);
  }
  return out;
}

bool pathValid(const HybridPath& path, const HybridValidity& validity) {
  if (path.states.empty() || path.primitives.size() + 1 != path.states.size()) {
    return false;
  }
  if (!hybridStateValid(validity, path.states.front())) {
    return false;
  }
  for (size_t i = 0; i < path.primitives.size(); ++i) {
    const std::optional<Primitive> p = validPrimitive(validity, path.states[i], path.states[i + 1]);
    if (!p || *p != path.primitives[i]) {
      return false;
    }
  }
  return true;
}

}  // namespace needlebench::planning
