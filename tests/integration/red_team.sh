#!/usr/bin/env bash
# The red team's C++ routes (tests/red_team/*.cpp), each built out of tree against an installed
# needlebench, as a user's executor or tracker is: control.cpp must compile, and every other
# route must fail to compile with the error its first line names (`// expect: REGEX`, grep -E). Usage:
#   red_team.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
work="$build/it_red_team"
prefix="$work/prefix"
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" >"$work/install.log"
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
cmake -S "$src/tests/red_team" -B "$work/project" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" "${launcher[@]}" >"$work/configure.log" ||
  fail "configure tests/red_team: $(tail -20 "$work/configure.log")"
refused=0
for route in "$src"/tests/red_team/*.cpp; do
  name=$(basename "$route" .cpp)
  expect=$(sed -n '1s|^// expect: ||p' "$route")
  [ -n "$expect" ] || fail "$name: no '// expect:' line"
  log="$work/$name.log"
  if cmake --build "$work/project" --target "rt_$name" >"$log" 2>&1; then
    [ "$expect" = "compiles" ] || fail "$name compiled against the installed package: the route is open"
    echo "ok: $name compiles (written the documented way)"
  else
    [ "$expect" != "compiles" ] || fail "$name does not compile: $(grep -m3 error "$log")"
    grep -qE -- "$expect" "$log" || fail "$name failed, but not with '$expect': $(grep -m3 error "$log")"
    echo "refused at compile time: $name ($expect)"
    refused=$((refused + 1))
  fi
done
[ "$refused" -ge 9 ] || fail "only $refused routes tried"
echo "$refused C++ routes refused at compile time"
