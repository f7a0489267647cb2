#include "util/checks.hpp"

#include <cmath>
#include <stdexcept>

namespace needlebench::util {

void requireNonNegative(double value, const std::string& field) {
  // `!(value >= 0)` so that NaN fails too.
  if (!std::isfinite(value) || !(value >= 0.0)) {
    throw std::invalid_argument(field + " must be finite and >= 0, got " + std::to_string(value));
  }
}

}  // namespace needlebench::util
