#include "util/format.hpp"

#include <cstdio>

namespace needlebench::util {

std::string format(const char* fmt, double a, double b, double c) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), fmt, a, b, c);
  return buf;
}

}  // namespace needlebench::util
