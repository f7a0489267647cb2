#include "util/duration.hpp"

#include <cmath>
#include <cstdio>

namespace needlebench::util {

std::string formatDuration(double seconds) {
  if (!std::isfinite(seconds)) return "?";
  const long total = std::lround(seconds < 0 ? 0.0 : seconds);
  char buffer[32];
  if (total >= 3600) {
    std::snprintf(buffer, sizeof buffer, "%ld:%02ld:%02ld", total / 3600, (total / 60) % 60,
                  total % 60);
  } else {
    std::snprintf(buffer, sizeof buffer, "%ld:%02ld", total / 60, total % 60);
  }
  return buffer;
}

}  // namespace needlebench::util
