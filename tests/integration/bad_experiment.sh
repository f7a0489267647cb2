#!/usr/bin/env bash
# Writes a bad experiment file into DIR and checks that `needlebench run` rejects it with exit
# status 2 and one stderr line naming the file (malformed) or the key (unknown_key, grid_value).
# Usage: bad_experiment.sh malformed|unknown_key|grid_value DIR NEEDLEBENCH
set -eu
kind="$1"
dir="$2"
nb="$3"
here="$(cd "$(dirname "$0")" && pwd)"
mkdir -p "$dir"
case "$kind" in
  malformed)
    yaml="$dir/it_malformed.yaml"
    # An unclosed flow sequence: a YAML syntax error with a line:column mark.
    printf 'name: it_malformed\nconditions: [\n  - label: a\n' >"$yaml"
    needle="$yaml"
    ;;
  unknown_key)
    yaml="$dir/it_unknown_key.yaml"
    printf 'name: it_unknown_key\ntrials: 2\nbogus_key: 3\nconditions:\n  - label: a\n' >"$yaml"
    needle="bogus_key"
    ;;
  grid_value)
    yaml="$dir/it_grid_value.yaml"
    # The second value of a grid key out of range: named by its index, at its own line:column.
    printf 'name: it_grid_value\ngrid:\n  perturbation.magnitude: [0.1, 2]\n' >"$yaml"
    needle="it_grid_value.yaml:3:33: key 'grid.perturbation.magnitude[1]': must be in [0, 1.5]"
    ;;
  *)
    echo "unknown kind '$kind'" >&2
    exit 64
    ;;
esac
exec bash "$here/expect_exit.sh" -m "$needle" 2 "$nb" run "$yaml" --out "$dir/it_bad_run"
