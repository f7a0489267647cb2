#!/usr/bin/env bash
# Runs a command and checks its exit status. Usage:
#   expect_exit.sh [-m TEXT] [-f FILE] CODE command [args...]
# -m TEXT: stderr must contain TEXT (the file or key the error names).
# -f FILE: FILE is removed first and must exist (non-empty) afterwards.
# For a non-zero CODE stderr must be exactly one line: the CLI's contract for bad input.
set -u
text=""
file=""
while getopts "m:f:" opt; do
  case "$opt" in
    m) text="$OPTARG" ;;
    f) file="$OPTARG" ;;
    *) echo "usage: $0 [-m TEXT] [-f FILE] CODE cmd..." >&2; exit 64 ;;
  esac
done
shift $((OPTIND - 1))
if [ $# -lt 2 ]; then echo "usage: $0 [-m TEXT] [-f FILE] CODE cmd..." >&2; exit 64; fi
want="$1"
shift
[ -n "$file" ] && rm -f "$file"

err="$(mktemp)"
trap 'rm -f "$err"' EXIT
"$@" 2>"$err"
got=$?
fail=0
if [ "$got" -ne "$want" ]; then
  echo "FAIL: exit status $got, expected $want: $*" >&2
  fail=1
fi
if [ "$want" -ne 0 ]; then
  lines=$(wc -l <"$err")
  if [ "$lines" -ne 1 ]; then
    echo "FAIL: stderr has $lines lines, expected 1" >&2
    fail=1
  fi
fi
if [ -n "$text" ] && ! grep -qF -- "$text" "$err"; then
  echo "FAIL: stderr does not mention '$text'" >&2
  fail=1
fi
if [ -n "$file" ] && [ ! -s "$file" ]; then
  echo "FAIL: $file was not written" >&2
  fail=1
fi
if [ "$fail" -ne 0 ]; then
  echo "--- stderr:" >&2
  cat "$err" >&2
  exit 1
fi
exit 0
