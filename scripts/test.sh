#!/usr/bin/env bash
# Set-up, Release build, and the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# The viewer's tests render the page in a real headless browser.
bash scripts/install_chromium.sh
bash scripts/build.sh -DNEEDLE_BUILD_TESTS=ON -DNEEDLE_BUILD_BENCH=ON
ctest --test-dir "${BUILD_DIR:-build}" --output-on-failure -j "$(nproc)"
