#!/usr/bin/env bash
# `make demo`: the simulator and the localizer on the bundled basement map, once per odometry
# noise condition (none, gaussian, drift), each for DURATION s of sim time at RATE x real time,
# headless; then scripts/mcl_report.py writes the plots, TUM trajectories and summary.json to
# OUT and the table is printed with the issue's targets checked.
# Environment: OUT (results/demo), MAP (maps/basement.yaml), DURATION (60), RATE (4), SEED (1),
# PARTICLES (4000), CONDITIONS ("none gaussian drift"), GUI (1: RViz on the runs), OVERRIDES (a
# rosparam yaml loaded after cfg/sim.yaml, e.g. one with `sensor_model: likelihood_field`).
# Then one racing run (issue #16): maps/switchback.yaml at up to 8 m/s with the sweeping lidar
# and moderate wheel slip, cfg/race.yaml over cfg/sim.yaml, RACE_DURATION (60) s of sim time;
# its report goes to OUT/racing. RACING=0 skips it.
# Needs the package built and its workspace sourced (the Makefile does both).
set -euo pipefail
export PATH=/usr/bin:/bin:$PATH
root=$(cd "$(dirname "$0")/.." && pwd)
out=$(mkdir -p "${OUT:-$root/results/demo}" && cd "${OUT:-$root/results/demo}" && pwd)
map=$(cd "$(dirname "${MAP:-$root/maps/basement.yaml}")" && pwd)/$(basename "${MAP:-basement.yaml}")
duration=${DURATION:-60}
rate=${RATE:-4}
seed=${SEED:-1}
particles=${PARTICLES:-4000}
conditions=${CONDITIONS:-none gaussian drift}
overrides=${OVERRIDES:+$(cd "$(dirname "$OVERRIDES")" && pwd)/$(basename "$OVERRIDES")}
# Lockstep (docs/simulator.md): each scan waits for the localizer's answer to the previous one, so
# the figures do not depend on how busy the machine is. LOCKSTEP=false: the live pace, where a
# localizer that falls behind drops scans (the rate column shows it).
lockstep=${LOCKSTEP:-true}
rviz=false
if [ "${GUI:-}" = 1 ]; then
  if [ -n "${DISPLAY:-}" ]; then rviz=true; else echo "run_demo: GUI=1 but no DISPLAY: headless"; fi
fi

# A private master on a free port: the demo never talks to a roscore the user has running.
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("", 0)); print(s.getsockname()[1])')
export ROS_MASTER_URI=http://localhost:$port
export ROS_LOG_DIR=$out/ros_log

# One simulated run: run_sim NAME CSV [sim.launch args...]; fails the demo when it fails or
# logs nothing.
run_sim() {
  local name=$1 csv=$2
  shift 2
  rm -f "$csv"
  # The evaluator ends the launch after `duration`; the timeout only guards against a hang.
  # In lockstep a slow localizer stretches the wall time: a wider guard then.
  local slack limit
  slack=$([ "$lockstep" = true ] && echo 20 || echo 3)
  limit=$(python3 -c "print(int(60 + $slack * $duration / max($rate, 0.25)))")
  if ! timeout --kill-after=10 "$limit" roslaunch -p "$port" racecar_mcl sim.launch \
      rate:="$rate" seed:="$seed" particles:="$particles" duration:="$duration" csv:="$csv" \
      rviz:="$rviz" lockstep:="$lockstep" output:=screen "$@" >"$out/$name.log" 2>&1; then
    echo "run_demo: the $name run failed or timed out; its log: $out/$name.log" >&2
    tail -20 "$out/$name.log" >&2
    exit 1
  fi
  if [ "$(($(wc -l <"$csv") - 1))" -lt 1 ]; then
    echo "run_demo: the $name run logged no estimates; see $out/$name.log" >&2
    exit 1
  fi
}

runs=()
start=$(date +%s)
for cond in $conditions; do
  echo "run_demo: $cond odometry, ${duration} s of sim time at ${rate}x on $(basename "$map") ..."
  run_sim "$cond" "$out/$cond.csv" map:="$map" odometry_noise:="$cond" \
    localizer_overrides:="$overrides"
  runs+=(--run "$cond=$out/$cond.csv")
done

title="racecar_mcl on $(basename "$map" .yaml): $particles particles, seed $seed"
python3 "$root/scripts/mcl_report.py" "${runs[@]}" --out "$out" --map "$map" \
  --title "$title${overrides:+, $(basename "$overrides")}"
python3 - "$out/summary.json" <<'PY'
import json, math, sys
# The targets of issue #5 (after convergence, every condition).
targets = [("rmse_xy_m", 0.05, "position RMSE <= 0.05 m"),
           ("p95_xy_m", 0.10, "position p95 <= 0.10 m"),
           ("mean_abs_yaw_rad", math.radians(1.0), "mean |yaw error| <= 1 deg"),
           ("converge_s", 1.0, "converged within 1 s")]
summary = json.load(open(sys.argv[1]))
failed = 0
for name, run in summary.items():
    for key, limit, text in targets:
        value = run.get(key)
        ok = value is not None and value <= limit
        failed += not ok
        print(f"  {'ok  ' if ok else 'MISS'} {name:9s} {text}: {value}")
print("run_demo: all targets met" if not failed else f"run_demo: {failed} target(s) missed")
PY

if [ "${RACING:-1}" != 0 ]; then
  race_map=$root/maps/switchback.yaml
  duration=${RACE_DURATION:-60}
  mkdir -p "$out/racing"
  echo "run_demo: racing, up to 8 m/s with moderate slip, ${duration} s of sim time on" \
    "$(basename "$race_map") ..."
  run_sim racing "$out/racing/race.csv" map:="$race_map" race:=true speed:=8 slip:=moderate \
    odometry_noise:=gaussian localizer_overrides:="$root/cfg/race.yaml"
  python3 "$root/scripts/mcl_report.py" --run "race=$out/racing/race.csv" \
    --out "$out/racing" --map "$race_map" \
    --title "racecar_mcl racing on $(basename "$race_map" .yaml): $particles particles, seed $seed"
  python3 - "$out/racing/summary.json" <<'PY'
import json, math, sys
# The targets of issue #16 (8 m/s, moderate slip, deskew on), after convergence.
targets = [("rmse_xy_m", 0.05, "position RMSE <= 0.05 m"),
           ("p95_abs_cross_track_m", 0.05, "cross-track p95 <= 0.05 m"),
           ("max_xy_m", 0.30, "max <= 0.30 m"),
           ("mean_abs_yaw_rad", math.radians(1.0), "mean |heading error| <= 1 deg")]
run = next(iter(json.load(open(sys.argv[1])).values()))
missed = 0
for key, limit, text in targets:
    value = run.get(key)
    ok = value is not None and value <= limit
    missed += not ok
    shown = "none" if value is None else (
        f"{math.degrees(value):.2f} deg" if key.endswith("_rad") else f"{value:.4f} m")
    print(f"  {'ok  ' if ok else 'MISS'} racing    {text}: {shown}")
print("run_demo: racing targets met" if not missed else f"run_demo: {missed} racing target(s) missed")
PY
fi
echo "run_demo: $(($(date +%s) - start)) s; results in $out (summary.json, *.png, *.csv, *.tum;" \
  "racing/)"
