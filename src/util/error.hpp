// Error types shared by all modules.
#pragma once

#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace needlebench::util {

// Bad input from the user: a file, a key, a name. The CLI prints what() on one line and exits
// with status 2. The message names the file (and line:column and key where there is one).
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What is known about a simulation error: the MuJoCo warning or error kind ("bad qacc",
// "mju_error", "non-finite state", ...), the degree of freedom it named and that DOF's joint (-1
// and "" when none), the simulated time before MuJoCo reset the state (NaN when unknown) and
// MuJoCo's own messages.
struct SimulationFault {
  std::string kind;
  int dof = -1;
  std::string joint;
  double time = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::string> messages;
};

// The simulation became invalid (MuJoCo warning or error, NaN, instability). Errors of the trial,
// not of the program: the runner records the trial as E and goes on.
class SimulationError : public std::runtime_error {
 public:
  explicit SimulationError(const std::string& what, SimulationFault fault = {})
      : std::runtime_error(what), fault_(std::move(fault)) {}
  const SimulationFault& fault() const { return fault_; }

 private:
  SimulationFault fault_;
};

}  // namespace needlebench::util
