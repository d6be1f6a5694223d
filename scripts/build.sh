#!/usr/bin/env bash
# Configures and builds needle in Release into ./build (set BUILD_DIR to change), and makes
# the Python module importable: `python3 -c "import needle"`.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${BUILD_DIR:-build}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build_dir" -j "$(nproc)"
# The Python module: a needle.pth in the user's site-packages names the build tree's package
# (<build>/python/needle), for the interpreter it was built for (Debian's python3) and for the
# python3 first in PATH (another interpreter of the same version loads it too; numpy it
# needs only for arrays).
if [[ -f "$build_dir/python/needle/__init__.py" ]]; then
  built_for=$(sed -n 's/^Python3_EXECUTABLE:[A-Z]*=//p' "$build_dir/CMakeCache.txt")
  for python in "$built_for" python3; do
    site=$("$python" -c 'import site; print(site.getusersitepackages() if site.ENABLE_USER_SITE else "")' \
           2>/dev/null) || continue
    [[ -n $site ]] || continue
    mkdir -p "$site"
    realpath "$build_dir/python" >"$site/needle.pth"
  done
fi
