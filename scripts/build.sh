#!/usr/bin/env bash
# Configures (once) and builds binpick in ./build with Ninja, Release, ccache when present.
# Usage: scripts/build.sh [cmake --build args...]   e.g. scripts/build.sh --target binpick
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BINPICK_BUILD_DIR:-$root/build}"
if [ ! -f "$build/build.ninja" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" "$@"
