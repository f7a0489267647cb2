// Error types shared by all modules.
#pragma once

#include <stdexcept>
#include <string>

namespace needlebench::util {

// Bad input from the user: a file, a key, a name. The CLI prints what() on one line and exits
// with status 2. The message names the file (and line:column and key where there is one).
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The simulation became invalid (MuJoCo warning, NaN, instability). Errors of the trial, not of
// the program: the runner records the trial as E and goes on.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace needlebench::util
