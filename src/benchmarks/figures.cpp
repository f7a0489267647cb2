#include "benchmarks/figures.hpp"

#include <stdlib.h>

#include <thread>

#include <mujoco/mujoco.h>

#include "util/build_info.hpp"

namespace needlebench::benchmarks {

BenchFigures machineFigures() {
  double load[1] = {0.0};
  return {{"hardware_threads", std::thread::hardware_concurrency()},
          {"load_average_at_end", getloadavg(load, 1) == 1 ? load[0] : -1.0},
          {"mujoco", mj_versionString()},
          {"git_revision", util::buildInfo().revision},
          {"source_state", util::buildInfo().source_state}};
}

}  // namespace needlebench::benchmarks
