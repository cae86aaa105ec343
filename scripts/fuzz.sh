#!/usr/bin/env bash
# `make fuzz`: builds the libFuzzer harnesses in fuzz/ with clang (installing it when missing)
# into build/fuzz and runs each for FUZZ_SECONDS (default 600), two at a time. Each harness
# fuzzes a working copy of its committed seeds (build/fuzz/corpus/<harness>; fuzz/corpus is
# never written); crashes go to build/fuzz/artifacts, logs to build/fuzz/logs. Prints a line
# per harness and a JSON line; exits 1 when any harness found something. See docs/fuzzing.md.
#   FUZZ_SECONDS=60 make fuzz                    a quick run
#   FUZZ_HARNESSES="scan pose" make fuzz         some harnesses only
#   FUZZ_JOBS=1 make fuzz                        one harness at a time
set -euo pipefail
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:$PATH
cd "$(dirname "$0")/.."

FUZZ_SECONDS=${FUZZ_SECONDS:-600}
FUZZ_JOBS=${FUZZ_JOBS:-2}
read -r -a HARNESSES <<<"${FUZZ_HARNESSES:-scan grid map_file pose}"
OUT=build/fuzz

SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }

# clang 14 with its runtime (libFuzzer, sanitizers) where apt has it (Debian 12, Ubuntu 22.04),
# else the distribution's default clang (Ubuntu 20.04 / Noetic: clang 10, whose
# libclang-common-10-dev ships libFuzzer).
CXX=clang++-14
if ! { installed clang-14 && installed libclang-rt-14-dev; }; then
  if apt-cache show clang-14 libclang-rt-14-dev >/dev/null 2>&1; then
    echo "fuzz: installing clang-14 libclang-rt-14-dev"
    $SUDO apt-get update -qq
    $SUDO apt-get install -y -qq --no-install-recommends clang-14 libclang-rt-14-dev
  else
    CXX=clang++
    if ! installed clang; then
      echo "fuzz: clang-14 is not packaged here: installing clang"
      $SUDO apt-get update -qq
      $SUDO apt-get install -y -qq --no-install-recommends clang
    fi
  fi
fi

echo "fuzz: building the harnesses with $CXX into $OUT"
mkdir -p "$OUT"
cmake -S fuzz -B "$OUT" -DCMAKE_CXX_COMPILER="$CXX" -DCMAKE_BUILD_TYPE= \
  >"$OUT/configure.log" 2>&1 || { cat "$OUT/configure.log"; exit 1; }
cmake --build "$OUT" -j 2 >"$OUT/build.log" 2>&1 ||
  { tail -50 "$OUT/build.log"; exit 1; }
mkdir -p "$OUT/artifacts" "$OUT/logs"

run() {  # harness: fuzz it, leave its status in logs/<harness>.rc
  local h=$1 start end rc=0
  local dict=()
  if [ -f "fuzz/$h.dict" ]; then dict=("-dict=fuzz/$h.dict"); fi
  mkdir -p "$OUT/corpus/$h"
  cp fuzz/corpus/"$h"/* "$OUT/corpus/$h/"
  start=$(date +%s)
  "$OUT/${h}_fuzz" -max_total_time="$FUZZ_SECONDS" -timeout=10 -rss_limit_mb=2048 \
    -max_len=10000 -print_final_stats=1 -artifact_prefix="$OUT/artifacts/$h-" "${dict[@]}" \
    "$OUT/corpus/$h" >"$OUT/logs/$h.log" 2>&1 || rc=$?
  end=$(date +%s)
  echo "$rc $((end - start))" >"$OUT/logs/$h.rc"
}

echo "fuzz: ${#HARNESSES[@]} harnesses, ${FUZZ_SECONDS} s each, $FUZZ_JOBS at a time"
for h in "${HARNESSES[@]}"; do
  [ -x "$OUT/${h}_fuzz" ] || { echo "fuzz: no harness $h" >&2; exit 1; }
  rm -f "$OUT/logs/$h.rc"
  while [ "$(jobs -rp | wc -l)" -ge "$FUZZ_JOBS" ]; do wait -n || true; done
  run "$h" &
done
wait

failed=0
json=""
for h in "${HARNESSES[@]}"; do
  log="$OUT/logs/$h.log"
  read -r rc secs <"$OUT/logs/$h.rc"
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  rss=$(grep -o 'stat::peak_rss_mb: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  last=$(grep -E '^#[0-9]+' "$log" | tail -1 || true)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  corp=$(sed -n 's/.* corp: \([0-9]*\).*/\1/p' <<<"$last")
  status=ok
  if [ "$rc" != 0 ]; then
    status=FAILED
    failed=$((failed + 1))
  fi
  artifacts=$(find "$OUT/artifacts" -name "$h-*" -newer "$OUT/build.log" | sort | tr '\n' ' ')
  printf 'fuzz %-9s %-6s %10s execs %6s/s  cov %5s  ft %6s  corpus %5s  %4ss  rss %5s MB %s\n' \
    "$h" "$status" "${execs:-?}" "${rate:-?}" "${cov:-?}" "${ft:-?}" "${corp:-?}" "$secs" \
    "${rss:-?}" "${artifacts:+ artifacts: $artifacts}"
  if [ "$rc" != 0 ]; then
    grep -E 'ERROR|INVARIANT|SUMMARY|runtime error' "$log" | head -5 | sed 's/^/    /'
  fi
  json+="${json:+, }{\"harness\": \"$h\", \"status\": \"$status\", \"exit_code\": $rc,"
  json+=" \"execs\": ${execs:-null}, \"execs_per_sec\": ${rate:-null}, \"cov\": ${cov:-null},"
  json+=" \"ft\": ${ft:-null}, \"corpus\": ${corp:-null}, \"seconds\": $secs,"
  json+=" \"peak_rss_mb\": ${rss:-null}}"
done
echo "{\"fuzz\": [$json], \"seconds_per_harness\": $FUZZ_SECONDS, \"failed\": $failed}"
if [ "$failed" != 0 ]; then
  echo "fuzz: $failed harness(es) found a crash, a leak, a timeout or a broken invariant:" \
    "see $OUT/logs and $OUT/artifacts; replay with $OUT/<harness>_replay <file>" >&2
  exit 1
fi
