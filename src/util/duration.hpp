// Wall-clock durations as people read them: "m:ss" or "h:mm:ss".
#pragma once

#include <string>

namespace needlebench::util {

// Rounded to whole seconds; negative values count as 0, non-finite ones print "?".
std::string formatDuration(double seconds);

}  // namespace needlebench::util
