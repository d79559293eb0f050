#!/usr/bin/env bash
# The main job on the repo's own default: install what is missing, build, and run it.
# Until work detection lands, the main job validates the shipped example work command list and
# prints it back normalised (binpick validate).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" --target binpick
build="${BINPICK_BUILD_DIR:-$root/build}"
echo "+ binpick validate examples/work_commands.json"
"$build/tools/binpick" validate "$root/examples/work_commands.json"
echo "binpick: examples/work_commands.json is a valid work command list"
