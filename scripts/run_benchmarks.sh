#!/usr/bin/env bash
# `make bench`: raycast_bench and mcl_bench on the project's basement map and, when ../shared is
# present, on the Stata basement maps (RangeLibc's benchmark map, the MIT filter's map); then
# map_scale_bench on the campus map and basement_fixed (issue #17). Figures go to stdout and to
# $1/*.txt / *.jsonl.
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
# MAP_SCALE_ONLY=1: only the map-scale part at the end (issue #17).
if [ -z "${MAP_SCALE_ONLY:-}" ]; then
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
fi
# Issue #17: the campus-size map (generated into build/maps when missing) against the MIT
# basement_fixed map, one thread, 4,000 particles x 61 beams, beam model, tracking along a route;
# the two maps alternate, MAP_SCALE_ROUNDS times each, one process per run (RSS is per process).
# The medians and the ratio go into one summary line. A shared machine is noisy: medians only.
campus="$root/build/maps/campus.yaml"
[ -f "$campus" ] || python3 "$root/scripts/make_maps.py" --campus --out "$root/build/maps"
rounds=${MAP_SCALE_ROUNDS:-3}
scale="$out/map_scale_bench.jsonl"
: > "$scale"
for round in $(seq "$rounds"); do
  echo "== map_scale_bench round $round: campus"
  /usr/bin/time -v rosrun racecar_mcl map_scale_bench --map "$campus" --threads 1 --seconds 30 \
    --params "$root/cfg/campus.yaml" \
    2> "$out/map_scale_time_campus_$round.txt" | tee -a "$out/map_scale_bench.txt" |
    grep '^{' >> "$scale"
  grep -E "Maximum resident|Elapsed" "$out/map_scale_time_campus_$round.txt" || true
  if [ -f "$shared/basement_fixed.map.yaml" ]; then
    echo "== map_scale_bench round $round: basement_fixed"
    rosrun racecar_mcl map_scale_bench --map "$shared/basement_fixed.map.yaml" \
      --route "$root/cfg/routes/basement_fixed.route.yaml" --params "$root/cfg/campus.yaml" \
      --threads 1 --seconds 30 |
      tee -a "$out/map_scale_bench.txt" | grep '^{' >> "$scale"
  fi
done
python3 - "$scale" <<'PY'
import json, statistics, sys
runs = [json.loads(line) for line in open(sys.argv[1])]
campus = [r for r in runs if r["map"] == "campus.yaml"]
fixed = [r for r in runs if r["map"] == "basement_fixed.map.yaml"]
def med(rs, k):
    values = [r[k] for r in rs if r.get(k) is not None]
    return statistics.median(values) if values else None
out = {"summary": "map_scale", "runs_per_map": len(campus), "campus_cells": campus[0]["cells"],
       "campus_raycaster": campus[0]["raycaster"],
       "campus_rss_peak_mib": med(campus, "rss_peak_mib"),
       "campus_rss_tracking_mib": med(campus, "rss_tracking_mib"),
       "campus_startup_s": med(campus, "startup_s"),
       "campus_update_ms_p50": med(campus, "update_ms_p50"),
       "basement_fixed_update_ms_p50": med(fixed, "update_ms_p50"),
       "campus_global_start_s": med(campus, "global_start_s"),
       "campus_global_first_correction_s": med(campus, "global_first_correction_s")}
if fixed:
    out["ratio_campus_to_basement_fixed"] = out["campus_update_ms_p50"] / out["basement_fixed_update_ms_p50"]
    out["ratio_per_round"] = [c["update_ms_p50"] / f["update_ms_p50"] for c, f in zip(campus, fixed)]
print(json.dumps(out))
PY
