#!/usr/bin/env bash
# Set-up, Release build, the whole test suite, the sanitizer build and the fuzz targets.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# The viewer's tests render the page in a real headless browser.
bash scripts/install_chromium.sh
bash scripts/build.sh -DNEEDLE_BUILD_TESTS=ON -DNEEDLE_BUILD_BENCH=ON
ctest --test-dir "${BUILD_DIR:-build}" --output-on-failure -j "$(nproc)"
bash scripts/test_package.sh  # installed into a temporary prefix: examples/ and the Python module
# The fast unit tests under AddressSanitizer + UndefinedBehaviorSanitizer, then every parser
# fuzzed for a bounded time (FUZZ_SECONDS each); SKIP_SANITIZE=1 leaves both out.
if [[ "${SKIP_SANITIZE:-0}" != 1 ]]; then
  bash scripts/sanitize.sh
fi
