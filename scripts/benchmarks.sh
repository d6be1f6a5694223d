#!/usr/bin/env bash
# Regenerates the tables of docs/benchmarks.md: builds build/needle (Release) if needed, runs
# each suite with `needle bench <suite> --markdown`, and replaces the block between the
# suite's markers <!-- bench:<suite>:begin --> and <!-- bench:<suite>:end -->; the text
# around the blocks is left as it is. Every table is headed by its date, commit, machine and
# the command that reproduces it.
#
#   bash scripts/benchmarks.sh                 # every suite (about 20 min on 2 cores)
#   bash scripts/benchmarks.sh gap window      # only these
#
# NEEDLE_MACHINE names the machine in the headers (default: the shared 2-core Debian 12 VM
# the published figures come from); BUILD_DIR the build tree (default build).
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${BUILD_DIR:-build}
machine=${NEEDLE_MACHINE:-"shared 2-core Debian 12 VM"}
doc=docs/benchmarks.md
all=(gap window table1 forest office ablation flight unknown robustness)
suites=("$@")
[[ ${#suites[@]} -eq 0 ]] && suites=("${all[@]}")

# The options each suite is run with (the published tables).
options_for() {
  case "$1" in
    gap | window) echo "--repeats 5" ;;
    table1) echo "--repeats 3 --base-a-budget-ms 10000" ;;
    forest) echo "--seeds 20 --base-a-budget-ms 3000 --base-b-budget-ms 3000" ;;
    office) echo "--office-seeds 10 --base-a-budget-ms 3000 --base-b-budget-ms 3000" ;;
    ablation) echo "--repeats 1" ;;
    flight | unknown) echo "--seeds 20" ;;
    robustness) echo "--seeds 5 --flights 100" ;;
    *) echo "unknown suite '$1' (one of: ${all[*]})" >&2; return 2 ;;
  esac
}

for suite in "${suites[@]}"; do
  options_for "$suite" >/dev/null
  grep -qF "<!-- bench:$suite:begin -->" "$doc" || { echo "$doc has no block for '$suite'" >&2; exit 2; }
done

if [[ -f "$build_dir/CMakeCache.txt" ]]; then
  cmake --build "$build_dir" --target needle -j "$(nproc)"
else
  BUILD_DIR="$build_dir" bash scripts/build.sh -DNEEDLE_BUILD_TESTS=OFF -DNEEDLE_BUILD_BENCH=OFF
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for suite in "${suites[@]}"; do
  echo "== needle bench $suite $(options_for "$suite")" >&2
  # shellcheck disable=SC2046  # the options are words
  "$build_dir/needle" bench "$suite" $(options_for "$suite") --csv-dir out/bench \
    --markdown "$tmp/$suite.md" --machine "$machine" >/dev/null
  awk -v begin="<!-- bench:$suite:begin -->" -v end="<!-- bench:$suite:end -->" -v tables="$tmp/$suite.md" '
    $0 == begin { print; print ""; while ((getline line < tables) > 0) print line; skip = 1; next }
    $0 == end { skip = 0 }
    !skip { print }' "$doc" >"$tmp/doc.md"
  mv "$tmp/doc.md" "$doc"
  echo "== $doc: $suite updated" >&2
done
