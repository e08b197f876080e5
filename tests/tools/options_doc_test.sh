#!/usr/bin/env bash
# docs/options.md is what scripts/gen_docs makes from this build's `raslam config --defaults`, and
# scripts/gen_docs keeps every line the tool prints (its YAML blocks, joined, are that output).
#   options_doc_test.sh SOURCE_DIR RASLAM
set -euo pipefail
source_dir=$1 raslam=$2
work=$(mktemp -d "${TMPDIR:-/tmp}/raslam-options-doc.XXXXXX")
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

bash "$source_dir/scripts/gen_docs" "$raslam" "$work/options.md" >/dev/null

# The generator: the YAML blocks of what it wrote, joined, are exactly the tool's output.
"$raslam" config --defaults >"$work/defaults.yaml"
[ -s "$work/defaults.yaml" ] || fail "'$raslam config --defaults' printed nothing"
awk '/^```yaml$/ { inside = 1; next } /^```$/ { inside = 0; next } inside' "$work/options.md" >"$work/blocks.yaml"
cmp -s "$work/defaults.yaml" "$work/blocks.yaml" ||
  fail "scripts/gen_docs lost or changed lines of 'raslam config --defaults':
$(diff "$work/defaults.yaml" "$work/blocks.yaml" | head -20)"

# The committed file.
if [ ! -f "$source_dir/docs/options.md" ]; then
  fail "no docs/options.md: run 'bash scripts/gen_docs' and commit it"
elif ! cmp -s "$source_dir/docs/options.md" "$work/options.md"; then
  fail "docs/options.md differs from what this build's 'raslam config --defaults' gives (an option was added,
removed or changed): run 'bash scripts/gen_docs' after building and commit docs/options.md. Difference:
$(diff "$source_dir/docs/options.md" "$work/options.md" | head -40)"
fi

[ "$failures" -eq 0 ] || exit 1
echo "docs/options.md matches $raslam config --defaults ($(wc -l <"$work/defaults.yaml") lines)"
