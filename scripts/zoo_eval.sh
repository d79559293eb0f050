#!/usr/bin/env bash
# Work detection over the part zoo (docs/part-zoo.md): for every part of a set, a synthetic
# dataset of bins is generated and scored with `binpick dataset eval`; prints a table per part
# and the aggregate (median and worst over parts) against issue 35's goals.
#
#   scripts/zoo_eval.sh [--set dev|test] [--scenes N] [--parts-per-scene K] [--seed S] [--out DIR]
#
# Defaults: the test set, 20 scenes of 20 parts, seed 0 (the test set is judged on new seeds:
# pass a seed not used before), DIR = build/zoo_eval. Needs a built binpick (scripts/build.sh).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BINPICK_BUILD_DIR:-$root/build}"
binpick="$build/tools/binpick"
set_name=test scenes=20 parts=20 seed=0 out="$build/zoo_eval"
while [ $# -gt 0 ]; do
  case "$1" in
    --set) set_name="$2"; shift 2 ;;
    --scenes) scenes="$2"; shift 2 ;;
    --parts-per-scene) parts="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "zoo_eval.sh: unknown argument $1 (see --help)" >&2; exit 1 ;;
  esac
done
case "$set_name" in dev|test) ;; *) echo "zoo_eval.sh: --set must be dev or test" >&2; exit 1 ;; esac
[ -x "$binpick" ] || { echo "zoo_eval.sh: no $binpick; run scripts/build.sh first" >&2; exit 1; }
mkdir -p "$out"
"$binpick" -q parts zoo --set "$set_name" --out "$out/meshes"
names=$(/usr/bin/python3 -c "import json,sys; print(' '.join(p['name'] for p in json.load(open(sys.argv[1]))))" "$out/meshes/zoo.json")
: > "$out/results.txt"
for name in $names; do
  echo "+ $name: generate $scenes scenes of $parts, evaluate" >&2
  rm -rf "$out/bins/$name"
  "$binpick" -q dataset generate --part "$out/meshes/$name.stl" --scenes "$scenes" --parts-per-scene "$parts" \
    --seed "$seed" --out "$out/bins/$name" > /dev/null
  line=$("$binpick" -q dataset eval --dataset "$out/bins/$name" --part 1 --no-cache | tail -n 1)
  echo "$name $line" >> "$out/results.txt"
done
/usr/bin/python3 - "$out/results.txt" "$set_name" "$scenes" "$parts" "$seed" <<'EOF'
import re, statistics, sys
path, set_name, scenes, parts, seed = sys.argv[1:]
rows = []
for line in open(path):
    m = re.match(r"(\S+)\s+obj 1\s+(\d+)\s+([\d.]+)%\s+([\d.]+)%\s+([\d.]+)% \((\d+)/(\d+)\)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+(\d+)\s+(\d+)", line)
    if not m:
        sys.exit(f"zoo_eval.sh: could not read the evaluation of: {line.strip()}")
    name = m.group(1)
    rows.append((name, float(m.group(3)), float(m.group(4)), float(m.group(5)), float(m.group(10)), int(m.group(11)), int(m.group(12))))
print(f"Work detection on the zoo's {set_name} set: {scenes} scenes of {parts} parts per part, seed {seed}")
print("| part | top-1 pick-grade | top-5 | recall (>= 50% visible) | AR | ten best, median | worst |")
print("|---|---|---|---|---|---|---|")
for name, t1, t5, rec, ar, med, worst in rows:
    print(f"| {name} | {t1:.1f}% | {t5:.1f}% | {rec:.1f}% | {ar:.3f} | {med} ms | {worst} ms |")
col = lambda k: [r[k] for r in rows]
print()
print(f"top-1: median {statistics.median(col(1)):.1f}%, worst {min(col(1)):.1f}% (goals 99%, 95%)")
print(f"recall: median {statistics.median(col(3)):.1f}%, worst {min(col(3)):.1f}% (goals 95%, 85%); AR median {statistics.median(col(4)):.3f} (goal 0.9)")
print(f"ten best: median over parts {statistics.median(col(5)):.0f} ms, worst part {max(col(5))} ms (goals 250 ms, 400 ms)")
EOF
