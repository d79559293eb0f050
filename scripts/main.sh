#!/usr/bin/env bash
# The main job on the repo's own default: install what is missing, build, and run it.
# `binpick simulate` on the shipped cell: the manipulation module empties a physics-settled bin
# of 25 T-LESS obj_19 parts onto the tray through the spec's interfaces, printing each
# WorkResult and a summary; the run folder build/main_job/run holds every spec message and
# report.html.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" --target binpick
build="${BINPICK_BUILD_DIR:-$root/build}"
out="$build/main_job/run"
rm -rf "$out"
echo "+ binpick simulate --work-type 19 --seed 1 --out $out" >&2
"$build/tools/binpick" simulate --work-type 19 --seed 1 --out "$out"
echo "binpick: report written to $out/report.html" >&2
