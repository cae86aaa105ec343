# racecar_mcl: the two commands are `make demo` and `make test` (see README.md).
SHELL := /bin/bash
# Debian's python3 must come first: a pyenv shim lacks the ROS Python modules.
export PATH := /usr/bin:/bin:/usr/sbin:/sbin:$(PATH)

# `NATIVE=1` builds with -march=native into its own workspace (build/ws-native).
NATIVE ?=
# `SANITIZE=asan` (ASan + UBSan) or `SANITIZE=tsan` (TSan) builds with the sanitizer into its
# own workspace (build/ws-asan, build/ws-tsan): make test-asan / test-tsan, docs/sanitizers.md.
SANITIZE ?=
SANITIZER_asan := address
SANITIZER_tsan := thread
GUI ?=
WS := build/ws$(if $(NATIVE),-native,)$(if $(SANITIZE),-$(SANITIZE),)
BUILD_TYPE ?= $(if $(SANITIZE),RelWithDebInfo,Release)
CMAKE_ARGS ?=
# ccache, when installed, with one cache for every checkout next to this one (paths relative to
# the parent directory hash alike).
CCACHE := $(shell command -v ccache 2>/dev/null)
export CCACHE_BASEDIR := $(abspath ..)
ALL_CMAKE_ARGS := -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) $(if $(NATIVE),-DMCL_NATIVE=ON,) \
  $(if $(SANITIZE),-DMCL_SANITIZE=$(SANITIZER_$(SANITIZE)),) \
  $(if $(CCACHE),-DCMAKE_CXX_COMPILER_LAUNCHER=$(CCACHE),) $(CMAKE_ARGS)
PKG_BUILD := $(WS)/build/racecar_mcl
SETUP := source $(WS)/install/setup.bash
SHARED := $(abspath ..)/shared/data/maps/stata_basement
BENCH_OUT := results
NOETIC := $(wildcard /opt/ros/noetic/setup.bash)
ROS_ENV := $(if $(NOETIC),source /opt/ros/noetic/setup.bash &&,)

.PHONY: all deps build test bench bench-global bench-racing accuracy demo soak format clean campus

all: build

deps:
	@bash scripts/setup_deps.sh

build:
	@mkdir -p $(WS) && touch build/COLCON_IGNORE
	@$(ROS_ENV) cd $(WS) && colcon build --base-paths ../.. \
	  --build-base build --install-base install --cmake-args $(ALL_CMAKE_ARGS)

test: deps build
	@$(SETUP) && cd $(PKG_BUILD) && ctest --output-on-failure

# The unit tests and the rostests under the sanitizers, each in its own workspace. Every finding
# fails the test. The rostests' processes (Debian's uninstrumented nodelet manager, roslaunch)
# get the sanitizer runtime by LD_PRELOAD from test/ros/run_rostest.sh, which also fails a
# rostest when a process left a sanitizer report. docs/sanitizers.md: options, suppressions.
SAN_DIR := $(abspath test/sanitizers)
SAN_ENV_asan := ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:abort_on_error=0:detect_stack_use_after_return=1:strict_init_order=1:check_initialization_order=1 \
  LSAN_OPTIONS=suppressions=$(SAN_DIR)/lsan.supp:print_suppressions=0 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  MCL_SANITIZER_PRELOAD=$$(g++ -print-file-name=libasan.so)
SAN_ENV_tsan := TSAN_OPTIONS=suppressions=$(SAN_DIR)/tsan.supp:second_deadlock_stack=1:history_size=4:ignore_noninstrumented_modules=1 \
  MCL_SANITIZER_PRELOAD=$$(g++ -print-file-name=libtsan.so)
CTEST_ARGS ?=
.PHONY: test-asan test-tsan sanitizer-ctest

test-asan: deps
	@$(MAKE) --no-print-directory SANITIZE=asan build sanitizer-ctest

test-tsan: deps
	@$(MAKE) --no-print-directory SANITIZE=tsan build sanitizer-ctest

sanitizer-ctest:
	@test -n "$(SANITIZE)" || { echo "sanitizer-ctest: run make test-asan or make test-tsan"; exit 1; }
	@$(SETUP) && cd $(PKG_BUILD) && $(SAN_ENV_$(SANITIZE)) ctest --output-on-failure $(CTEST_ARGS)

bench: build
	@mkdir -p $(BENCH_OUT)
	@$(SETUP) && bash scripts/run_benchmarks.sh $(BENCH_OUT)$(if $(NATIVE),/native,)

# The campus-size map (issue #17: 300 x 300 m at 5 cm, 36 M cells, a 36 MB pgm, never committed),
# generated into build/maps when missing (seeded: the same bytes every time, a few seconds).
CAMPUS := build/maps/campus.yaml
campus: $(CAMPUS)
$(CAMPUS): scripts/make_maps.py python/racecar_mcl/campus.py python/racecar_mcl/testmaps.py
	@python3 scripts/make_maps.py --campus --out build/maps

# Global localization, kidnapping and false-lost trials in the simulator (global_bench):
# writes results/global_localization.json and prints a table.
bench-global: build
	@mkdir -p $(BENCH_OUT)
	@$(SETUP) && rosrun racecar_mcl global_bench --map $(abspath maps/basement.yaml) \
	  --params $(abspath cfg/sim.yaml) --out $(abspath $(BENCH_OUT))/global_localization.json

# The localizer at racing speed (racing_bench, ROS-free), cfg/race.yaml over cfg/sim.yaml: speed
# caps 2, 5, 8 m/s x slip none, moderate, heavy x seeds 1-3, 30 s each (two laps at 8 m/s), deskew
# on and off on the same data, on maps/raceway and maps/switchback; JSON lines in
# BENCH_OUT/racing_<track>.jsonl, then the table over the seeds (scripts/racing_table.py).
# RACING_SEEDS, RACING_SECONDS change those; RACING_ARGS adds
# other racing_bench flags (e.g. "--speeds 8 --slip moderate").
RACING_SEEDS ?= 1,2,3
RACING_SECONDS ?= 30
RACING_ARGS ?=
bench-racing: build
	@mkdir -p $(BENCH_OUT)
	@$(SETUP) && for track in raceway switchback; do \
	  rosrun racecar_mcl racing_bench --map $(abspath maps)/$$track.yaml \
	    --params $(abspath cfg/sim.yaml) --overrides $(abspath cfg/race.yaml) --seeds $(RACING_SEEDS) \
	    --seconds $(RACING_SECONDS) --out $(abspath $(BENCH_OUT))/racing_$$track.jsonl $(RACING_ARGS) || exit 1; \
	done
	@python3 scripts/racing_table.py $(BENCH_OUT)/racing_raceway.jsonl \
	  $(BENCH_OUT)/racing_switchback.jsonl

# Accuracy on recorded data replayed with mcl_replay: simulation scenarios and, with
# ../shared/data, the CARMEN logs (Intel, Seattle, CSAIL, Freiburg 101; cfg/carmen.yaml, seeds
# 1-3) and the Wean Hall log (scripts/accuracy_bench.sh); one table.
accuracy: build
	@$(SETUP) && bash scripts/accuracy_bench.sh $(BENCH_OUT)/accuracy

# The simulator and the localizer on the bundled basement map under three odometry-noise
# conditions (scripts/run_demo.sh; GUI=1 opens RViz on the runs). Results in results/demo/.
demo: deps build
	@$(SETUP) && GUI=$(GUI) bash scripts/run_demo.sh

# Hours of simulated driving with kidnappings and map swaps through the nodelets: memory,
# latency and survival (scripts/soak.py; SOAK_DURATION [s] of sim time at SOAK_RATE x).
SOAK_DURATION ?= 7200
SOAK_RATE ?= 4
soak: build
	@$(SETUP) && python3 scripts/soak.py --duration $(SOAK_DURATION) --rate $(SOAK_RATE) \
	  --out $(abspath $(BENCH_OUT))/soak

format:
	clang-format -i $$(git ls-files '*.h' '*.cpp')

clean:
	rm -rf build

# libFuzzer harnesses of the core (fuzz/, docs/fuzzing.md): builds them with clang (installed
# when missing) and runs each for FUZZ_SECONDS, two at a time; fails on any finding.
FUZZ_SECONDS ?= 600
.PHONY: fuzz
fuzz:
	@FUZZ_SECONDS=$(FUZZ_SECONDS) bash scripts/fuzz.sh
