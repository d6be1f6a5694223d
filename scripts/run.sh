#!/usr/bin/env bash
# Set-up, Release build, and the main job: plan (and verify) the built-in default scenario,
# a 0.65 m slot in a wall, writing the 3-D viewer page to out/needle_gap.html.
# With arguments, runs `needle <arguments>` instead.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh -DNEEDLE_BUILD_TESTS=OFF -DNEEDLE_BUILD_BENCH=OFF
if [[ $# -eq 0 ]]; then
  mkdir -p out
  set -- plan gap --html out/needle_gap.html
fi
exec ./build/needle "$@"
