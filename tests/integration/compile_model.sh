#!/usr/bin/env bash
# mujoco-compile IN OUT prints "Done" and exits 0 even when it fails to load IN, so check its
# output and the compiled file instead. Usage: compile_model.sh MUJOCO_COMPILE IN OUT
set -u
compile="$1"
in="$2"
out="$3"
rm -f "$out"
log="$("$compile" "$in" "$out" 2>&1)"
rc=$?
echo "$log"
if [ "$rc" -ne 0 ] || echo "$log" | grep -qi "error" || [ ! -s "$out" ]; then
  echo "FAIL: mujoco-compile did not compile $in" >&2
  exit 1
fi
