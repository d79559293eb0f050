#!/usr/bin/env bash
# The main job on the repo's own default: install what is missing, build, and run it.
# Until the full simulation lands, the main job is work detection on a default bin: it
# generates one physics-settled bin of 30 T-LESS obj_19 parts seen by the 1280x1024 depth
# camera (seed 1), runs `binpick detect` on it, prints the spec's work recognition result list
# (JSON) and writes the overlay picture.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" --target binpick
build="${BINPICK_BUILD_DIR:-$root/build}"
out="$build/main_job"
part="$root/data/parts/tless/obj_19.stl"
rm -rf "$out/bin"
echo "+ binpick dataset generate --part data/parts/tless/obj_19.stl --scenes 1 --seed 1 --out $out/bin" >&2
"$build/tools/binpick" dataset generate --part "$part" --unit mm --scenes 1 --seed 1 --out "$out/bin" >&2
echo "+ binpick detect --model data/parts/tless/obj_19.stl --bop $out/bin --scene 0 --image 0 --json --overlay $out/detections.png" >&2
"$build/tools/binpick" detect --model "$part" --unit mm --bop "$out/bin" --scene 0 --image 0 --json \
  --overlay "$out/detections.png"
echo "binpick: overlay written to $out/detections.png" >&2
