#!/usr/bin/env bash
# `make bench`: raycast_bench and mcl_bench on the project's basement map and, when ../shared is
# present, on the Stata basement maps (RangeLibc's benchmark map, the MIT filter's map). Figures go to stdout and to $1/*.txt / *.jsonl.
set -euo pipefail
out=${1:-results}
mkdir -p "$out"
root=$(cd "$(dirname "$0")/.." && pwd)
threads=${BENCH_THREADS:-1,2}
run() {  # tool, name, args...
  local tool=$1 name=$2; shift 2
  echo "== $tool $* --threads $threads"
  rosrun racecar_mcl "$tool" "$@" --threads "$threads" | tee "$out/${tool}_$name.txt"
  grep '^{' "$out/${tool}_$name.txt" > "$out/${tool}_$name.jsonl"
}
shared="$root/../shared/data/maps/stata_basement"
run raycast_bench basement --map "$root/maps/basement.yaml"
if [ -f "$shared/basement_hallways_5cm.yaml" ]; then
  run raycast_bench stata_hallways --map "$shared/basement_hallways_5cm.yaml"
else
  echo "== skipping the Stata basement maps: $shared not found (../shared absent)"
fi
if [ -f "$shared/basement_fixed.map.yaml" ]; then
  # The filter's setting (unknown blocks rays), with the fused score pass beside each method.
  run raycast_bench stata_fixed_mcl --map "$shared/basement_fixed.map.yaml" --queries mcl \
    --unknown occupied
fi
methods=bresenham,ray_marching,cddt,pcddt,lut
run mcl_bench basement --map "$root/maps/basement.yaml" --methods "$methods" --seconds 1
# Global localization's particle counts (issue #7): the lut's speed per ray must hold.
run mcl_bench basement_global --map "$root/maps/basement.yaml" --methods lut,pcddt \
  --particles 4000,100000,200000 --seconds 1
if [ -f "$shared/basement_fixed.map.yaml" ]; then
  run mcl_bench stata_fixed --map "$shared/basement_fixed.map.yaml" --methods "$methods" --seconds 1
fi
