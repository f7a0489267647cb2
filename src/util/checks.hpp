// Checks of settings that throw std::invalid_argument naming the offending field.
#pragma once

#include <string>

namespace needlebench::util {

// "<field> must be finite and >= 0, got <value>" unless it is (NaN is rejected too).
void requireNonNegative(double value, const std::string& field);

}  // namespace needlebench::util
