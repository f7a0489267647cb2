// MuJoCo's own error and warning messages, routed to the thread that caused them.
//
// mju_user_error and mju_user_warning are process-wide function pointers (MuJoCo's default
// handlers print to the terminal, write MUJOCO_LOG.TXT into the working directory and, for an
// error, exit the process). installMujocoHandlers() replaces both, once per process:
// - a warning is appended to the calling thread's message buffer; World::step drains it after
//   each mj_step (takeMujocoMessages), so the message ends in that trial's event log and E record,
//   never on the terminal;
// - an error (mju_error: e.g. "mj_stackAlloc: Stack overflow") throws sim::MujocoError out of the
//   MuJoCo call. Debian's libmujoco 2.2.2 is built with unwind tables (.eh_frame), so the
//   exception crosses its C frames; it leaves that mjData's stack pointer where the failed call
//   had it, so World resets its mjData before passing the error on (mjData stays usable). The
//   trial that made the call ends E with the message, and the batch goes on.
#pragma once

#include <string>
#include <vector>

#include "util/error.hpp"

namespace needlebench::sim {

// An mju_error: MuJoCo could not go on with the call that raised it.
class MujocoError : public util::SimulationError {
 public:
  using util::SimulationError::SimulationError;
};

// Installs the handlers (idempotent, thread-safe). World and SceneModel call it.
void installMujocoHandlers();

// The MuJoCo warnings raised on this thread since the last call, oldest first; clears them.
std::vector<std::string> takeMujocoMessages();

}  // namespace needlebench::sim
