#!/usr/bin/env bash
# `cmake --install` into a temporary prefix, and a user's executor built out of tree against it
# with find_package(needlebench) (examples/executors), then run once. Usage:
#   install.sh BUILD_DIR SOURCE_DIR [PYTHON]
# Checks: the CLI, the library, every header of src/ but the runner's private ones (by directory), the CMake
# package (config, version, targets) and, with PYTHON, the Python package are installed; the
# installed CLI runs with its own library (relative RPATH) and validates an experiment (its
# embedded interpreter importing the installed package for a Python executor); the installed
# package imports from the prefix and loads an experiment; examples/executors configures and
# builds against the prefix alone and its needlebench_examples validates lpc_retry.yaml and runs
# one trial of the retrying executor.
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
python=${3:-}
work="$build/it_install"
prefix="$work/prefix"
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" >"$work/install.log"

[ -x "$prefix/bin/needlebench" ] || fail "no $prefix/bin/needlebench"
[ -n "$(find "$prefix" -name libneedlebench.so)" ] || fail "no libneedlebench.so under $prefix"
config=$(find "$prefix" -name needlebenchConfig.cmake)
[ -n "$config" ] || fail "no needlebenchConfig.cmake"
for f in needlebenchConfigVersion.cmake needlebenchTargets.cmake; do
  [ -f "$(dirname "$config")/$f" ] || fail "no $f beside $config"
done
# Every header of the library, wherever it lives under src/, but the runner's private ones (the
# referee and the executor context's wiring), which must not be installed.
private_header() { case "$1" in referee/*|execution/wiring.hpp) return 0 ;; esac; return 1; }
missing=0
while IFS= read -r h; do
  if private_header "$h"; then
    [ ! -e "$prefix/include/needlebench/$h" ] || { echo "installed: private src/$h" >&2; missing=1; }
  else
    [ -f "$prefix/include/needlebench/$h" ] || { echo "not installed: src/$h" >&2; missing=1; }
  fi
done < <(cd "$src/src" && find . -name '*.hpp' | sed 's|^\./||')
[ "$missing" -eq 0 ] || fail "headers installed wrongly under $prefix/include/needlebench"

# The installed CLI uses the installed library, not the build tree's.
libs=$(ldd "$prefix/bin/needlebench" | grep libneedlebench || true)
echo "$libs" | grep -q "$prefix" || fail "the installed CLI links $libs, not the prefix's"
"$prefix/bin/needlebench" run "$src/experiments/smoke.yaml" --validate --out "$work/out" \
  >"$work/validate.log" || fail "installed needlebench run --validate: $(cat "$work/validate.log")"
grep -q "valid" "$work/validate.log" || fail "no 'valid' in $(cat "$work/validate.log")"
[ ! -e "$work/out" ] || fail "--validate wrote $work/out"

if [ -n "$python" ]; then
  pkg=$(find "$prefix" -path '*-packages/needlebench/__init__.py' | head -1)
  [ -n "$pkg" ] || fail "no Python package under $prefix"
  site=$(dirname "$(dirname "$pkg")")
  case "$site" in
    "$prefix"/lib/python3*/dist-packages) ;;
    *) fail "Python package in $site, not in Debian's layout <prefix>/lib/python3*/dist-packages" ;;
  esac
  # Imported from the prefix alone (the build tree is not on the path), and it works.
  (cd "$work" && PYTHONPATH="$site" "$python" - "$src" "$prefix" <<'PY') || fail "Python package"
import sys
import needlebench as nb
src, prefix = sys.argv[1], sys.argv[2]
assert nb.__file__.startswith(prefix), nb.__file__
assert nb._core.__file__.startswith(prefix), nb._core.__file__
exp = nb.load_experiment(src + "/experiments/smoke.yaml")
assert len(exp.conditions) == 3, exp
print("python:", nb.__file__)
PY
  # The installed CLI's embedded interpreter: a Python executor is imported at load time.
  "$prefix/bin/needlebench" run "$src/examples/python/smoke_python.yaml" --validate \
    --out "$work/out_py" >"$work/validate_py.log" ||
    fail "installed needlebench, Python executor: $(cat "$work/validate_py.log")"
fi

# A user's executor, out of tree: examples/executors against the prefix alone.
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
cmake -S "$src/examples/executors" -B "$work/examples" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" "${launcher[@]}" >"$work/examples_configure.log" ||
  fail "configure examples/executors: $(tail -20 "$work/examples_configure.log")"
cmake --build "$work/examples" -j 2 >"$work/examples_build.log" 2>&1 ||
  fail "build examples/executors: $(tail -30 "$work/examples_build.log")"
grep -q "warning:" "$work/examples_build.log" && fail "warnings: $(grep warning: "$work/examples_build.log")"
exe="$work/examples/needlebench_examples"
ldd "$exe" | grep libneedlebench | grep -q "$prefix" || fail "$exe does not link the prefix's library"
"$exe" run "$src/examples/executors/lpc_retry.yaml" --validate --out "$work/out_ex" \
  >"$work/examples_validate.log" || fail "needlebench_examples run --validate"
# One trial of the retrying executor (condition 1, lpc_retry), perturbation off to keep it short.
"$exe" trial -f "$src/examples/executors/lpc_retry.yaml" --condition 1 --trial 0 \
  --set perturbation.enabled=false >"$work/examples_trial.log" ||
  fail "needlebench_examples trial: $(tail -5 "$work/examples_trial.log")"
grep -q "^outcome: " "$work/examples_trial.log" || fail "no outcome in $(cat "$work/examples_trial.log")"
grep "^outcome: " "$work/examples_trial.log"
echo "installed into $prefix; examples/executors built against it and ran"
