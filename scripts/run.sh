#!/usr/bin/env bash
# Set-up, Release build, and the main job on the built-in default scenario.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
./build/needle "${@:-version}"
