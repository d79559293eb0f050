#!/usr/bin/env bash
# Installs every Debian 12 package binpick builds and tests with. Idempotent: when everything
# is already present it only runs dpkg-query and returns in well under a second.
#
# Usage: scripts/install-deps.sh            (as root, or with sudo available)
set -euo pipefail

packages=(
  # toolchain
  cmake ninja-build g++ ccache pkg-config
  # the design set (DESIGN.md)
  libpcl-dev libopencv-dev libopencv-contrib-dev libeigen3-dev
  libfcl-dev liboctomap-dev libompl-dev libembree-dev libassimp-dev
  libbullet-dev libbullet-extras-dev liburdfdom-dev
  nlohmann-json3-dev libcli11-dev libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  # the BOP-format compatibility test runs on Debian's python3
  python3-numpy python3-imageio python3-png
  # the simulate report's screenshot test opens it in a headless browser
  chromium
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
  [ "$status" = "installed" ] || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} missing packages: ${missing[*]}"
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to apt-get install" >&2; exit 1; }
  sudo="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
