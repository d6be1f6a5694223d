#!/usr/bin/env bash
# Installs Debian's Chromium, used headless by tests/viz to render the HTML report.
# Idempotent and non-interactive; runs apt-get as root (through sudo when not root).
set -euo pipefail
if command -v chromium >/dev/null 2>&1; then
  exit 0
fi
sudo_cmd=""
if [[ $(id -u) -ne 0 ]]; then
  sudo_cmd="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$sudo_cmd apt-get update -qq
$sudo_cmd env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends chromium
command -v chromium >/dev/null 2>&1
