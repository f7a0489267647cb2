#!/usr/bin/env bash
# The key reference committed in experiments/README.md (between the schema markers) is what
# `needlebench schema --markdown` prints: fails with the difference otherwise.
# Usage: schema_doc.sh NEEDLEBENCH README
set -eu
nb="$1"
readme="$2"
begin=$(grep -c '^<!-- schema:begin' "$readme" || true)
end=$(grep -c '^<!-- schema:end' "$readme" || true)
if [ "$begin" -ne 1 ] || [ "$end" -ne 1 ]; then
  echo "FAIL: $readme must hold one '<!-- schema:begin' and one '<!-- schema:end' line" >&2
  exit 1
fi
generated=$(mktemp)
committed=$(mktemp)
trap 'rm -f "$generated" "$committed"' EXIT
"$nb" schema --markdown >"$generated"
awk '/^<!-- schema:begin/ { on = 1; next } /^<!-- schema:end/ { on = 0 } on' "$readme" >"$committed"
if ! diff -u "$committed" "$generated"; then
  echo "FAIL: the key reference in $readme is not the schema's: run scripts/update_schema_doc" >&2
  exit 1
fi
