#!/usr/bin/env bash
# Headless RViz screenshot of the simulator demo (launch/sim.launch rviz:=true, rviz/sim.rviz).
#   scripts/rviz_screenshot.sh [seconds] [out.png] [roslaunch args...]
#     seconds   sim seconds to let the car drive before the capture (default 20; rate 1, so
#               about as many wall seconds, plus ~5 s to start and stop)
#     out.png   where to write the PNG (default docs/img/rviz_sim_demo.png, relative to the repo)
#     the rest  extra sim.launch arguments, e.g. seed:=2 odometry_noise:=drift
# Starts Xvfb on a free display, a roscore on a free port and the launch (basement map, rate 1,
# RViz), waits until the sim clock reaches `seconds` (+1, the sim clock starts at 1 s), captures
# the RViz window with ImageMagick's `import`, and stops everything it started, also on error
# or Ctrl-C. Needs the package built and its setup file sourced (`make build`, then
# `source build/ws/install/setup.bash`), Debian's xvfb, imagemagick and x11-utils (xwininfo).
# RViz renders with Mesa's software OpenGL (llvmpipe). KEEP_LOGS=1 keeps the ROS logs.
set -euo pipefail
set -m  # each background job in its own process group (and not ignoring SIGINT)
export PATH=/usr/bin:/bin:$PATH  # Debian's python3 and ImageMagick first

root=$(cd "$(dirname "$0")/.." && pwd)
case ${1:-} in -h | --help) sed -n '2,13s/^# \{0,1\}//p' "$0"; exit 0 ;; esac
seconds=${1:-20}
out=${2:-docs/img/rviz_sim_demo.png}
shift $(($# < 2 ? $# : 2))
case $out in /*) ;; *) out="$root/$out" ;; esac
[[ $seconds =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "seconds must be a number: $seconds" >&2; exit 2; }
for tool in Xvfb import xwininfo roscore roslaunch rospack; do
  command -v "$tool" > /dev/null || { echo "missing: $tool" >&2; exit 1; }
done
rospack find racecar_mcl > /dev/null 2>&1 \
  || { echo "racecar_mcl not found: source build/ws/install/setup.bash" >&2; exit 1; }

tmp=$(mktemp -d /tmp/rviz_screenshot.XXXXXX)
chmod 700 "$tmp"
xvfb='' core='' launch='' clock=''
stop() {  # pid, signal, seconds: signal its process group, wait, then SIGKILL the group
  local pid=$1 sig=$2 wait_s=$3
  [ -n "$pid" ] && kill -0 "$pid" 2> /dev/null || return 0
  kill -"$sig" -- -"$pid" 2> /dev/null || kill -"$sig" "$pid" 2> /dev/null || true
  for _ in $(seq $((wait_s * 10))); do kill -0 "$pid" 2> /dev/null || return 0; sleep 0.1; done
  kill -KILL -- -"$pid" 2> /dev/null || true
}
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  disown -a 2> /dev/null || true  # no job-control notices for the jobs stopped below
  stop "$clock" TERM 5
  stop "$launch" INT 30  # roslaunch escalates to SIGTERM on its nodes after 15 s
  stop "$core" INT 15
  stop "$xvfb" TERM 5
  wait 2> /dev/null || true
  if [ "$rc" -ne 0 ] || [ -n "${KEEP_LOGS:-}" ]; then
    echo "logs: $tmp" >&2
  else
    rm -rf "$tmp"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Xvfb picks a free display itself (-displayfd) and writes its number.
Xvfb -displayfd 9 -screen 0 1280x900x24 -nolisten tcp 9> "$tmp/display" > "$tmp/xvfb.log" 2>&1 &
xvfb=$!
for _ in $(seq 100); do [ -s "$tmp/display" ] && break; sleep 0.1; done
[ -s "$tmp/display" ] || { echo "Xvfb did not start (see $tmp/xvfb.log)" >&2; exit 1; }
export DISPLAY=:$(head -n1 "$tmp/display")

port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("", 0)); print(s.getsockname()[1])')
export ROS_MASTER_URI=http://localhost:$port ROS_LOG_DIR=$tmp/ros XDG_RUNTIME_DIR=$tmp
export LIBGL_ALWAYS_SOFTWARE=1
echo "display $DISPLAY, ROS master port $port, waiting for sim time $((${seconds%.*} + 1)) s" >&2
roscore -p "$port" > "$tmp/roscore.log" 2>&1 &
core=$!
for _ in $(seq 100); do rosparam get /rosdistro > /dev/null 2>&1 && break; sleep 0.3; done
rosparam get /rosdistro > /dev/null 2>&1 || { echo "roscore did not start" >&2; exit 1; }

roslaunch racecar_mcl sim.launch map:="$root/maps/basement.yaml" rate:=1 rviz:=true "$@" \
  > "$tmp/launch.log" 2>&1 &
launch=$!

# Until the sim clock reaches 1 + seconds (wall-time limit: 3x that + 90 s). In the background,
# so that `wait` returns at once on a signal.
python3 - "$seconds" "$launch" > "$tmp/clock.log" 2>&1 << 'EOF' &
import os, sys, time
import rospy
target, launch = 1.0 + float(sys.argv[1]), int(sys.argv[2])
deadline = time.time() + 3 * target + 90
def alive():
    try:
        os.kill(launch, 0)
        return True
    except OSError:
        return False
while not rospy.has_param('/use_sim_time'):  # set by the launch before it starts the nodes
    if time.time() > deadline or not alive():
        sys.exit('the launch did not start')
    time.sleep(0.2)
rospy.init_node('rviz_screenshot_clock', anonymous=True, disable_signals=True)
while rospy.get_time() < target:
    if time.time() > deadline or not alive():
        sys.exit('sim time %.1f s, not %.1f s: the simulator is stuck or the launch died' %
                 (rospy.get_time(), target))
    time.sleep(0.2)
EOF
clock=$!
wait "$clock" || { cat "$tmp/clock.log" >&2; exit 1; }
clock=''

win=$(xwininfo -root -tree | sed -n 's/^ *\(0x[0-9a-f]*\) "[^"]* - RViz".*/\1/p' | head -n1)
[ -n "$win" ] || { echo "no RViz window on $DISPLAY (see $tmp/launch.log)" >&2; exit 1; }
mkdir -p "$(dirname "$out")"
import -window "$win" -resize '1200x>' -strip "PNG:$out"
sd=$(identify -format '%[fx:standard_deviation]' "$out")
if awk -v sd="$sd" 'BEGIN { exit !(sd < 0.02) }'; then
  echo "warning: $out is nearly uniform (RViz rendered nothing?)" >&2
fi
echo "wrote $out ($(identify -format '%wx%h' "$out"), $(($(stat -c %s "$out") / 1024)) KB)" >&2
# Warnings and errors of the run so far (the launch's output), for the record.
n=$(grep -a -c -E '\[ *(WARN|ERROR|FATAL)\]' "$tmp/launch.log" || true)
echo "$n warning/error lines in the launch output so far (at most 20 below)" >&2
grep -a -E '\[ *(WARN|ERROR|FATAL)\]' "$tmp/launch.log" | sed 's/\x1b\[[0-9;]*m//g' \
  | head -n 20 >&2 || true
