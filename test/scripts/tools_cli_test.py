#!/usr/bin/env python3
"""The command lines of the programs in src/tools/: --help names every flag with its type and
default and exits 0; an unknown flag, a missing required flag or an unparsable value prints one
line naming it plus "see --help" and exits 2.

Usage: tools_cli_test.py NAME=PATH ... (the ctest passes the built programs).
"""

import re
import subprocess
import sys
import unittest

TOOLS = {}

# Every flag the scripts, the Makefile and the docs pass, per tool (latency_bench: its private
# ROS parameters), and a few "(=default)" texts the help must show.
FLAGS = {
    "raycast_bench": ["map", "methods", "queries", "threads", "theta-bins", "repeat", "seed",
                      "unknown"],
    "mcl_bench": ["map", "models", "methods", "particles", "beams", "threads", "seconds",
                  "rounds"],
    "mcl_replay": ["bag", "map", "params", "set", "scan-topic", "odom-topic", "odom-source",
                   "initial-pose", "global", "reference", "laser-pose", "out", "agree-fraction",
                   "agree-hold", "min-processed", "no-odom-path", "quiet"],
    "global_bench": ["map", "params", "runs", "kidnap-runs", "seconds", "tracking-seconds",
                     "threads", "out", "set"],
    "map_scale_bench": ["map", "route", "params", "particles", "beams", "threads", "seconds",
                        "global-particles", "global-threads", "set"],
    "sim_to_bag": ["map", "out", "route", "duration", "odometry-noise", "seed", "speed",
                   "repeated-scan-stamps", "backward-odometry", "slip", "race", "sweep"],
    "sim_bench": ["maps", "speed", "seconds", "rounds", "seed", "out"],
    "racing_bench": ["map", "params", "overrides", "set", "particles", "speeds", "slip", "seeds",
                     "seconds", "odometry-noise", "out", "trace"],
    "mcl_calibrate": ["bag", "map", "poses", "params", "set", "scan-topic", "laser-pose",
                      "max-gap", "stamp-tolerance", "skip", "out", "min-beams", "min-scans",
                      "max-iterations"],
    "latency_bench": ["_map_file", "_route_file", "_rate", "_duration", "_speed",
                      "_transform_tolerance", "_warmup", "_beams"],
}
DEFAULTS = {
    "raycast_bench": ["--repeat INT (=5)", "--theta-bins INT (=108)",
                      "--unknown free|occupied (=free)"],
    "mcl_bench": ["--seconds NUM (=1.5)", "--beams LIST (=61,100)"],
    "mcl_replay": ["--min-processed NUM (=0.95)", "--out DIR (=results/replay)",
                   "--scan-topic TOPIC (=/scan)", "--agree-fraction NUM (=0.85)"],
    "global_bench": ["--runs INT (=20)", "--out FILE (=results/global_localization.json)"],
    "map_scale_bench": ["--particles INT (=4000)", "--global-particles INT (=100000)"],
    "sim_to_bag": ["--duration NUM (=30)", "--odometry-noise NAME (=gaussian)",
                   "--slip NAME (=none)", "--sweep NUM (=0)"],
    "sim_bench": ["--speed NUM (=8)", "--rounds INT (=3)"],
    "racing_bench": ["--speeds LIST (=2,5,8)", "--seconds NUM (=15)", "--particles INT (=4000)"],
    "mcl_calibrate": ["--max-gap NUM (=0.2)", "--out FILE (=beam_model.yaml)",
                      "--min-beams INT (=2000)", "--scan-topic TOPIC (=/scan)"],
    "latency_bench": ["(=40)", "(=1081)"],
}
# Flags each tool needs, and a command line with an unparsable value.
REQUIRED = {"raycast_bench": ["--map"], "mcl_bench": ["--map"], "mcl_replay": ["--bag", "--map"],
            "sim_to_bag": ["--map", "--out"], "mcl_calibrate": ["--bag", "--map", "--poses"]}
UNPARSABLE = {
    "raycast_bench": (["--map", "m.yaml", "--repeat", "five"], "repeat"),
    "mcl_bench": (["--map", "m.yaml", "--seconds", "1.5s"], "seconds"),
    "mcl_replay": (["--bag", "b.bag", "--map", "m.yaml", "--min-processed", "most"],
                   "min-processed"),
    "global_bench": (["--runs", "2.5"], "runs"),
    "map_scale_bench": (["--seconds", "ten"], "seconds"),
    "sim_to_bag": (["--map", "m.yaml", "--out", "o.bag", "--duration", "long"], "duration"),
    "sim_bench": (["--rounds", "many"], "rounds"),
    "racing_bench": (["--seconds", "long"], "seconds"),
    "mcl_calibrate": (["--bag", "b.bag", "--map", "m.yaml", "--poses", "/r", "--max-gap", "1s"],
                      "max-gap"),
}


def run(tool, *args):
    return subprocess.run([TOOLS[tool], *args], capture_output=True, text=True, timeout=60)


class CommandLineTest(unittest.TestCase):

    def test_help_names_every_flag_with_its_default(self):
        for tool, flags in FLAGS.items():
            with self.subTest(tool=tool):
                p = run(tool, "--help")
                self.assertEqual(p.returncode, 0, p.stderr)
                text = p.stdout
                self.assertIn(f"usage: {tool} ", text)
                for flag in flags:
                    pattern = (rf"^\s+{re.escape(flag)}:=" if flag.startswith("_") else
                               rf"^\s+--{re.escape(flag)}(\s|$)")
                    self.assertRegex(text, re.compile(pattern, re.M), f"{tool}: {flag}")
                for default in DEFAULTS[tool]:
                    self.assertIn(default, text, tool)

    def test_an_unknown_flag_exits_2_naming_it(self):
        for tool in FLAGS:
            with self.subTest(tool=tool):
                p = run(tool, "--no-such-flag", "1")
                self.assertEqual(p.returncode, 2, p.stderr)
                self.assertEqual(len(p.stderr.strip().splitlines()), 1, p.stderr)
                self.assertIn("--no-such-flag", p.stderr)
                self.assertIn("see --help", p.stderr)
                self.assertEqual(p.stdout, "")

    def test_an_abbreviated_flag_is_unknown(self):
        p = run("mcl_replay", "--bag", "b.bag", "--map", "m.yaml", "--sett", "{}")
        self.assertEqual(p.returncode, 2)
        self.assertIn("--sett", p.stderr)
        p = run("raycast_bench", "--ma", "m.yaml")
        self.assertEqual(p.returncode, 2)

    def test_a_missing_required_flag_exits_2_naming_it(self):
        for tool, required in REQUIRED.items():
            with self.subTest(tool=tool):
                p = run(tool)
                self.assertEqual(p.returncode, 2, p.stderr)
                self.assertTrue(any(flag in p.stderr for flag in required), p.stderr)
                self.assertIn("see --help", p.stderr)

    def test_an_unparsable_value_exits_2_naming_the_flag(self):
        for tool, (args, flag) in UNPARSABLE.items():
            with self.subTest(tool=tool):
                p = run(tool, *args)
                self.assertEqual(p.returncode, 2, p.stderr)
                self.assertEqual(len(p.stderr.strip().splitlines()), 1, p.stderr)
                self.assertIn(flag, p.stderr)
                self.assertIn("see --help", p.stderr)

    def test_values_the_tools_check_themselves_exit_2(self):
        base = ["--bag", "/nonexistent.bag", "--map", "m.yaml"]
        for args, flag in ((["--initial-pose", "1,2"], "initial-pose"),
                           (["--laser-pose", "0.2,0,x"], "laser-pose"),
                           (["--min-processed", "1.5"], "min-processed"),
                           (["stray"], "stray")):
            with self.subTest(args=args):
                p = run("mcl_replay", *base, *args)
                self.assertEqual(p.returncode, 2, p.stderr)
                self.assertIn(flag, p.stderr)
        base = ["--bag", "/nonexistent.bag", "--map", "m.yaml", "--poses", "/reference"]
        for args, flag in ((["--laser-pose", "0.2,0"], "laser-pose"),
                           (["--min-scans", "2"], "min-scans"),
                           (["--max-gap", "0"], "max-gap"),
                           (["--stamp-tolerance", "-1"], "stamp-tolerance"),
                           (["--max-iterations", "0"], "max-iterations"),
                           (["--skip", "-1"], "skip"),
                           (["--min-beams", "0"], "min-beams")):
            with self.subTest(args=args):
                p = run("mcl_calibrate", *base, *args)
                self.assertEqual(p.returncode, 2, p.stderr)
                self.assertIn(flag, p.stderr)
        p = run("raycast_bench", "--map", "m.yaml", "--unknown", "maybe")
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertIn("--unknown", p.stderr)
        p = run("mcl_bench", "--map", "m.yaml", "--threads", "1,two")
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertIn("--threads", p.stderr)
        p = run("sim_to_bag", "--map", "m.yaml", "--out", "o.bag", "--slip", "icy")
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertIn("--slip", p.stderr)
        for args, flag in ((["--speeds", "2,fast"], "--speeds"), (["--slip", "icy"], "--slip"),
                           (["--seeds", "1.5"], "--seeds"), (["--speeds", "12"], "--speeds"),
                           (["--trace", "/nonexistent/dir"], "--trace")):
            p = run("racing_bench", *args)
            self.assertEqual(p.returncode, 2, p.stderr)
            self.assertIn(flag, p.stderr)
        p = run("sim_bench", "--speed", "-1")
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertIn("--speed", p.stderr)

    def test_a_negative_value_is_a_value(self):
        # "-1,2,0" is the pose, not a flag: the command line is accepted and the run fails on
        # the missing bag (exit 1), not on its command line.
        p = run("mcl_replay", "--bag", "/nonexistent.bag", "--map", "m.yaml", "--initial-pose",
                "-1,2,0")
        self.assertEqual(p.returncode, 1, p.stderr)
        self.assertIn("cannot read the bag", p.stderr)
        p = run("mcl_replay", "--bag=/nonexistent.bag", "--map=m.yaml", "--global")
        self.assertEqual(p.returncode, 1, p.stderr)
        self.assertIn("cannot read the bag", p.stderr)


if __name__ == "__main__":
    for arg in sys.argv[1:]:
        name, path = arg.split("=", 1)
        TOOLS[name] = path
    missing = set(FLAGS) - set(TOOLS)
    if missing:
        sys.exit(f"tools_cli_test.py: no path for {sorted(missing)}")
    unittest.main(argv=sys.argv[:1])
