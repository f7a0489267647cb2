// Clocks for measuring costs: wall time since a point, and CPU time of the process (all its
// threads, e.g. a software renderer's helpers) or of the calling thread alone.
#pragma once

#include <chrono>

namespace needlebench::util {

using WallClock = std::chrono::steady_clock;

double secondsSince(WallClock::time_point start);
double processCpuSeconds();
double threadCpuSeconds();

}  // namespace needlebench::util
