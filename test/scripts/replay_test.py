#!/usr/bin/env python3
"""sim_to_bag -> mcl_replay -> mcl_report.py: the replay's metrics.json and the report's
summary.json agree on the same estimates, and the replay's outputs are well formed.

Usage: replay_test.py SIM_TO_BAG MCL_REPLAY (the ctest passes the built programs).
"""

import json
import os
import subprocess
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOOLS = {}


def run(*args):
    """Runs a command, returning its stdout; fails the test with its output otherwise."""
    p = subprocess.run(list(args), capture_output=True, text=True)
    if p.returncode != 0:
        raise AssertionError(f"{args[0]} failed ({p.returncode}):\n{p.stdout}\n{p.stderr}")
    return p.stdout


class ReplayTest(unittest.TestCase):
    """One simulated bag replayed and reported."""

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory()
        d = cls.dir.name
        cls.bag = os.path.join(d, "run.bag")
        run(TOOLS["sim_to_bag"], "--map", os.path.join(ROOT, "maps/small.yaml"), "--out",
            cls.bag, "--duration", "15", "--odometry-noise", "gaussian", "--seed", "4")
        cls.out = os.path.join(d, "replay")
        cls.stdout = run(TOOLS["mcl_replay"], "--bag", cls.bag, "--map",
                         os.path.join(ROOT, "maps/small.yaml"), "--params",
                         os.path.join(ROOT, "cfg/sim.yaml"), "--odom-source", "topic",
                         "--reference", "/reference", "--out", cls.out, "--set",
                         "{particles: 1000, threads: 1}", "--quiet")
        run(sys.executable, os.path.join(ROOT, "scripts/mcl_report.py"), "--run",
            "replay=" + os.path.join(cls.out, "estimates.csv"), "--out",
            os.path.join(d, "report"))

    @classmethod
    def tearDownClass(cls):
        cls.dir.cleanup()

    def test_metrics_agree_with_the_report(self):
        with open(os.path.join(self.out, "metrics.json")) as f:
            mine = json.load(f)
        with open(os.path.join(self.dir.name, "report", "summary.json")) as f:
            report = json.load(f)["replay"]
        for key in ("rmse_xy_m", "p95_xy_m", "max_xy_m", "mean_abs_yaw_rad", "converge_s",
                    "updates", "update_ms_p50", "update_ms_p99"):
            self.assertIn(key, mine)
            if isinstance(mine[key], float):
                self.assertAlmostEqual(mine[key], report[key], places=4, msg=key)
            else:
                self.assertEqual(mine[key], report[key], msg=key)
        self.assertEqual(mine["updates"], 601)
        self.assertLess(mine["rmse_xy_m"], 0.05)
        self.assertTrue(mine["converged"])

    def test_outputs_are_well_formed(self):
        with open(os.path.join(self.out, "estimate.tum")) as f:
            lines = f.read().splitlines()
        self.assertEqual(len(lines), 601)
        stamps = [float(line.split()[0]) for line in lines]
        self.assertEqual(stamps, sorted(stamps))
        for line in lines[:50]:
            fields = [float(v) for v in line.split()]
            self.assertEqual(len(fields), 8)
            self.assertAlmostEqual(sum(q * q for q in fields[4:]), 1.0, places=6)
        json_line = [l for l in self.stdout.splitlines() if l.startswith("{")][-1]
        record = json.loads(json_line)
        self.assertEqual(record["scans"], 601)
        self.assertEqual(record["stamps_out_of_order"], 0)
        self.assertGreater(record["scans_per_s"], 0)

    def test_an_absolute_tum_path_is_a_reference_file(self):
        # A path starting with '/' that names a file is the file, not a bag topic (it used to
        # fail with "no reference poses"): the replay's own estimates as the reference of a
        # second replay, which starts from the first of them.
        tum = os.path.abspath(os.path.join(self.out, "estimate.tum"))
        out = os.path.join(self.dir.name, "self_reference")
        run(TOOLS["mcl_replay"], "--bag", self.bag, "--map", os.path.join(ROOT, "maps/small.yaml"),
            "--params", os.path.join(ROOT, "cfg/sim.yaml"), "--odom-source", "topic",
            "--reference", tum, "--out", out, "--set", "{particles: 1000, threads: 1}", "--quiet")
        with open(os.path.join(out, "metrics.json")) as f:
            metrics = json.load(f)
        self.assertEqual(metrics["updates"], 601)
        self.assertLess(metrics["rmse_xy_m"], 0.05)  # two runs of the filter, not the same one

    def test_bad_arguments_fail_clearly(self):
        p = subprocess.run([TOOLS["mcl_replay"], "--bag", "/nonexistent.bag", "--map",
                            os.path.join(ROOT, "maps/small.yaml"), "--global"],
                           capture_output=True, text=True)
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("cannot read the bag", p.stderr)
        p = subprocess.run([TOOLS["mcl_replay"], "--bag", self.bag, "--map",
                            os.path.join(ROOT, "maps/small.yaml"), "--sett", "x"],
                           capture_output=True, text=True)
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("sett", p.stderr)


if __name__ == "__main__":
    TOOLS["sim_to_bag"], TOOLS["mcl_replay"] = sys.argv[1], sys.argv[2]
    unittest.main(argv=sys.argv[:1])
