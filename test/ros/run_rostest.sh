#!/usr/bin/env bash
# Runs one rostest for ctest: run_rostest.sh <file.test> <output dir>.
# Not `rostest --text`: in text mode rostest does not read the tests' results and exits 0 even
# when a test fails. Instead the results go to <output dir>/results (JUnit XML), the nodes' logs
# to <output dir>/log/<name> (not ~/.ros), and this prints the tests' "[metrics]" lines, and on
# a failure the tail of every node's log. rostest starts its own master on a free port.
set -u
test_file=$1
out=$2
name=$(basename "$test_file" .test)
log_dir="$out/log/$name"
rm -rf "$log_dir"
mkdir -p "$log_dir" "$out/results" "$out/ros_home" || exit 1
export ROS_LOG_DIR="$log_dir" ROS_HOME="$out/ros_home"

# Sanitizer runs (make test-asan / test-tsan, docs/sanitizers.md). MCL_SANITIZER_PRELOAD: the
# sanitizer runtime, preloaded into every process rostest starts (roslaunch, the master, Debian's
# uninstrumented nodelet manager that loads our nodelets, the test nodes). Each process writes
# its reports to $san_dir/report.<pid> rather than into a log the test may not read: any such
# file fails the test. MCL_TEST_TIME_SCALE (> 1 under sanitizers) multiplies the time-limit of
# each <test>; the test nodes read it too (test/ros/rostest_util.h).
san_dir="$out/sanitizer/$name"
rm -rf "$san_dir"
preload=""
if [ -n "${MCL_SANITIZER_PRELOAD:-}" ]; then
  mkdir -p "$san_dir" || exit 1
  for v in ASAN_OPTIONS LSAN_OPTIONS UBSAN_OPTIONS TSAN_OPTIONS; do
    export "$v=${!v:+${!v}:}log_path=$san_dir/report"
  done
  preload="$MCL_SANITIZER_PRELOAD${LD_PRELOAD:+:$LD_PRELOAD}"
fi
scale=${MCL_TEST_TIME_SCALE:-1}
if [ "$scale" != 1 ]; then
  # A copy of the launch file with every time-limit="N" multiplied (no test uses $(dirname)).
  scaled="$out/scaled/$name.test"
  mkdir -p "$out/scaled" || exit 1
  MCL_TEST_TIME_SCALE=$scale perl -pe \
    's/time-limit="([0-9.]+)"/sprintf("time-limit=\"%g\"", $1 * $ENV{MCL_TEST_TIME_SCALE})/ge' \
    "$test_file" >"$scaled" || exit 1
  test_file=$scaled
fi
start=$(date +%s)
LD_PRELOAD=${preload:-${LD_PRELOAD:-}} rostest --results-base-dir "$out/results" "$test_file"
rc=$?
echo "run_rostest: $name took $(($(date +%s) - start)) s, exit code $rc"
grep -rh '^\[metrics\]' "$log_dir" 2>/dev/null | sed "s/^\[metrics\]/[metrics] $name/"
if [ "$rc" != 0 ]; then
  for f in $(find "$log_dir" -name '*.log' | sort); do
    echo "===== $f (last 40 lines)"
    tail -n 40 "$f"
  done
fi
reports=$(find "$san_dir" -type f 2>/dev/null | sort)
if [ -n "$reports" ]; then
  for f in $reports; do
    echo "===== sanitizer report $f"
    cat "$f"
  done
  echo "run_rostest: $name: sanitizer reports (above)"
  rc=1
fi
exit "$rc"
