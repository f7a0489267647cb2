// printf-style formatting of up to three numbers into a string (event log lines, details).
#pragma once

#include <string>

namespace needlebench::util {

// `fmt` takes up to three doubles; the result is cut at 255 characters.
std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0);

}  // namespace needlebench::util
