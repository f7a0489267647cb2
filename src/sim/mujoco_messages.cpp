#include "sim/mujoco_messages.hpp"

#include <mujoco/mujoco.h>

#include <mutex>
#include <utility>

namespace needlebench::sim {
namespace {

// The one piece of per-thread state: each worker thread's undrained MuJoCo warnings.
thread_local std::vector<std::string> t_messages;

void onWarning(const char* message) { t_messages.emplace_back(message ? message : ""); }

// Must not return (MuJoCo's contract): the exception unwinds out of the failed MuJoCo call.
[[noreturn]] void onError(const char* message) {
  throw MujocoError(std::string("MuJoCo error: ") + (message ? message : ""));
}

}  // namespace

void installMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_warning = onWarning;
    mju_user_error = onError;
  });
}

std::vector<std::string> takeMujocoMessages() {
  std::vector<std::string> out;
  out.swap(t_messages);
  return out;
}

}  // namespace needlebench::sim
