// What every bench gives back besides its printed table: its figures, for scripts to compare
// runs (`needlebench bench --json FILE`), and the machine they were measured on.
#pragma once

#include <nlohmann/json.hpp>

namespace needlebench::benchmarks {

// One object per run, keys in the order they are printed.
using BenchFigures = nlohmann::ordered_json;

// The machine, read when called (so after a run, its load average at the end): hardware
// threads, load average, MuJoCo version, git revision and source state of the build.
BenchFigures machineFigures();

}  // namespace needlebench::benchmarks
