#!/usr/bin/env bash
# Installs the Debian 12 packages needle builds and tests with. Idempotent.
set -euo pipefail
packages=(
  cmake g++ make pkg-config
  # The Python module and its tests (python/): Debian's interpreter headers, pybind11, numpy, pytest.
  python3-dev pybind11-dev python3-numpy python3-pytest
  libeigen3-dev libnanoflann-dev libyaml-cpp-dev libcli11-dev libspdlog-dev libfmt-dev
  nlohmann-json3-dev libfcl-dev libccd-dev libmujoco-dev liblbfgs-dev liblzf-dev
  libqhull-dev libalglib-dev libjs-three
  libgtest-dev libgmock-dev googletest libbenchmark-dev zlib1g-dev
  # The sanitizer build and the fuzz targets (scripts/sanitize.sh): clang, its ASan / UBSan /
  # libFuzzer runtimes, and llvm-symbolizer for readable reports.
  clang libclang-rt-14-dev llvm
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo_cmd=""
  [[ $(id -u) -ne 0 ]] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
