#!/usr/bin/env bash
# Writes a bad experiment file into DIR and checks that `needlebench run` rejects it with exit
# status 2 and one stderr line naming the file (malformed) or the key (unknown_key, grid_value,
# utf8_label), before any trial runs: no output directory is written.
# utf8_label: experiments/exp1_baseline.yaml with the first byte of the label's "±" (C2 B1)
# dropped, leaving a lone 0xB1 (the fuzzing defect of issue 18).
# Usage: bad_experiment.sh malformed|unknown_key|grid_value|utf8_label DIR NEEDLEBENCH [SOURCE_DIR]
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
  utf8_label)
    yaml="$dir/it_utf8_label.yaml"
    python3 - "${4:?utf8_label needs SOURCE_DIR}/experiments/exp1_baseline.yaml" "$yaml" <<'PY'
import sys
text = open(sys.argv[1], "rb").read()
label = b'label: "0.2 \xc2\xb1 0.01"'
assert label in text, "exp1_baseline.yaml's label changed"
open(sys.argv[2], "wb").write(text.replace(label, b'label: "0.2 \xb1 0.01"'))
PY
    needle="it_utf8_label.yaml:22:12: key 'conditions[0].label': not valid UTF-8 (byte 0xB1 at offset 4"
    ;;
  *)
    echo "unknown kind '$kind'" >&2
    exit 64
    ;;
esac
out="$dir/it_bad_run_$kind"
rm -rf "$out"
bash "$here/expect_exit.sh" -m "$needle" 2 "$nb" run "$yaml" --out "$out"
if [ -e "$out" ]; then
  echo "FAIL: $out was written: the input must be refused before any trial runs" >&2
  exit 1
fi
