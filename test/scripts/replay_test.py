#!/usr/bin/env python3
"""sim_to_bag -> mcl_replay -> mcl_report.py: the replay's metrics.json and the report's
summary.json agree on the same estimates, and the replay's outputs are well formed. A replay that
processed, or by the check of the bag before the map could process, too few of the scans is
refused (exit 3, the counts, no figure).

Usage: replay_test.py SIM_TO_BAG MCL_REPLAY (the ctest passes the built programs).
"""

import json
import os
import shutil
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


def rewrite_bag(src, dst, scan=None, drop=(), scan_record_time=None):
    """Copies a bag, changing every /scan message with scan(k, msg) (k: its index) and its
    record time with scan_record_time(k, t), leaving out the topics in `drop`."""
    import rosbag  # Debian's python3-rosbag; imported here so that --help needs no ROS
    k = 0
    with rosbag.Bag(src) as inbag, rosbag.Bag(dst, "w") as outbag:
        for topic, msg, t in inbag.read_messages():
            if topic in drop:
                continue
            if topic == "/scan":
                if scan:
                    scan(k, msg)
                if scan_record_time:
                    t = scan_record_time(k, t)
                k += 1
            outbag.write(topic, msg, t)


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
        self.assertEqual(record["raycaster"], "lut")
        self.assertEqual(record["raycaster_note"], "")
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

    def test_the_json_names_the_raycaster_built_not_the_one_asked_for(self):
        # lut's table of maps/small.yaml exceeds a 0.5 MiB cap: tiled_lut is built and named.
        p = subprocess.run(
            [TOOLS["mcl_replay"], "--bag", self.bag, "--map", os.path.join(ROOT, "maps/small.yaml"),
             "--params", os.path.join(ROOT, "cfg/sim.yaml"), "--odom-source", "topic",
             "--reference", "/reference", "--out", os.path.join(self.dir.name, "tiled"), "--set",
             "{particles: 1000, threads: 1, lut_max_memory_mb: 0.5}", "--quiet"],
            capture_output=True, text=True, timeout=120)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        record = json.loads([l for l in p.stdout.splitlines() if l.startswith("{")][-1])
        self.assertEqual(record["raycaster"], "tiled_lut")
        self.assertIn("lut_max_memory_mb 0.5", record["raycaster_note"])
        self.assertIn("mcl_replay: raycaster tiled_lut: lut would need", p.stdout)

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


    def replay(self, bag, name, *extra, map_file=None):
        """mcl_replay on `bag` into a fresh directory that holds a stale estimates.csv and
        metrics.json of an "earlier run"; returns (process, out dir)."""
        out = os.path.join(self.dir.name, name)
        shutil.rmtree(out, ignore_errors=True)
        os.makedirs(out)
        for stale in ("estimates.csv", "metrics.json"):
            with open(os.path.join(out, stale), "w") as f:
                f.write('{"rmse_xy_m": 0.015}\n')
        p = subprocess.run(
            [TOOLS["mcl_replay"], "--bag", bag, "--map",
             map_file or os.path.join(ROOT, "maps/small.yaml"), "--params",
             os.path.join(ROOT, "cfg/sim.yaml"), "--odom-source", "topic", "--out", out, "--set",
             "{particles: 1000, threads: 1}", "--quiet", *extra],
            capture_output=True, text=True, timeout=120)
        return p, out

    def assertRefused(self, p, out, before_map):
        """Exit 3, no figure anywhere, the counts in the JSON line and metrics.json."""
        self.assertEqual(p.returncode, 3, p.stdout + p.stderr)
        self.assertNotIn("RMSE", p.stdout + p.stderr)
        self.assertIn("no accuracy figures reported", p.stderr)
        record = json.loads([l for l in p.stdout.splitlines() if l.startswith("{")][-1])
        self.assertTrue(record["refused"])
        self.assertEqual(record["refused_before_map"], before_map)
        with open(os.path.join(out, "metrics.json")) as f:
            metrics = json.load(f)
        self.assertEqual(metrics, record)
        self.assertNotIn("rmse_xy_m", metrics)
        self.assertFalse(os.path.exists(os.path.join(out, "estimates.csv")))
        return record

    def test_mostly_non_increasing_stamps_are_refused_before_the_map(self):
        # The held-out log's fault: the stamps of 599 of 601 scans do not increase (they
        # repeat the second one), which once gave "RMSE 0.015 m" from 2 estimates and exit 0.
        bag = os.path.join(self.dir.name, "repeated_stamps.bag")
        stamps = []

        def repeat_second(k, msg):
            stamps.append(msg.header.stamp)
            if k >= 2:
                msg.header.stamp = stamps[1]

        rewrite_bag(self.bag, bag, scan=repeat_second)
        # A map that does not exist: the refusal comes before the map is read.
        p, out = self.replay(bag, "repeated_stamps", "--reference", "/reference",
                             map_file=os.path.join(self.dir.name, "no_such_map.yaml"))
        record = self.assertRefused(p, out, before_map=True)
        self.assertIn("refused before loading the map", p.stderr)
        self.assertIn("at most 2 of the 601 scans on /scan", p.stderr)
        self.assertIn("599 stamps out of order", p.stderr)
        self.assertEqual((record["scans"], record["processed"], record["processed_at_most"],
                          record["stamps_out_of_order"]), (601, 0, 2, 599))

    def test_zero_stamps_without_odometry_are_refused_before_the_map(self):
        # The other held-out log: every scan stamped 0 and no odometry. It used to die with
        # rosbag's "Duration is out of dual 32-bit range", after building the raycaster.
        import rospy
        bag = os.path.join(self.dir.name, "zero_stamps.bag")

        def zero(k, msg):
            msg.header.stamp = rospy.Time(0)

        rewrite_bag(self.bag, bag, scan=zero, drop=("/odom",))
        missing_map = os.path.join(self.dir.name, "no_such_map.yaml")
        p, out = self.replay(bag, "zero_stamps", "--global", map_file=missing_map)
        record = self.assertRefused(p, out, before_map=True)
        self.assertIn("no odometry on /odom", p.stderr)
        self.assertIn("refused before loading the map", p.stderr)
        self.assertIn("601 without odometry", p.stderr)
        self.assertIn("601 scans stamped 0", p.stderr)
        self.assertNotIn("out of dual 32-bit range", p.stderr)
        self.assertEqual((record["scans"], record["zero_stamps"], record["no_odometry"]),
                         (601, 601, 601))
        # With the odometry kept, stamps 0 are outside it: refused the same way.
        rewrite_bag(self.bag, bag, scan=zero)
        p, out = self.replay(bag, "zero_stamps_odom", "--global", map_file=missing_map)
        self.assertRefused(p, out, before_map=True)
        self.assertIn("601 without odometry", p.stderr)

    def test_scans_recorded_at_time_0_are_named_not_lost(self):
        # rosbag (C++) takes a record time of 0 for invalid and leaves such messages out, with
        # one console line each: the replay says so once, with the count, before the map.
        import rospy
        bag = os.path.join(self.dir.name, "recorded_at_0.bag")
        rewrite_bag(self.bag, bag, scan_record_time=lambda k, t: rospy.Time(0) if k < 10 else t)
        p, _ = self.replay(bag, "recorded_at_0", "--reference", "/reference",
                           map_file=os.path.join(self.dir.name, "no_such_map.yaml"))
        self.assertEqual(p.returncode, 1, p.stderr)
        self.assertIn("recorded at time 0 (10 on /scan)", p.stderr)
        self.assertEqual(len(p.stderr.strip().splitlines()), 1, p.stderr)

    def test_too_few_processed_after_the_run_is_refused_and_the_threshold_is_a_flag(self):
        # Every 10th scan is malformed (angle_increment 0): the check of the headers passes,
        # the run drops 61 of 601 (90 % processed), below the default 0.95.
        bag = os.path.join(self.dir.name, "bad_scans.bag")

        def break_some(k, msg):
            if k % 10 == 0:
                msg.angle_increment = 0.0

        rewrite_bag(self.bag, bag, scan=break_some)
        p, out = self.replay(bag, "bad_scans", "--reference", "/reference")
        record = self.assertRefused(p, out, before_map=False)
        self.assertIn("refused: 540 of the 601 scans on /scan", p.stderr)
        self.assertIn("61 rejected", p.stderr)
        self.assertEqual((record["processed"], record["scans_rejected"]), (540, 61))
        p, out = self.replay(bag, "bad_scans_85", "--reference", "/reference",
                             "--min-processed", "0.85")
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("RMSE", p.stdout)
        with open(os.path.join(out, "metrics.json")) as f:
            metrics = json.load(f)
        self.assertEqual(metrics["updates"], 540)
        self.assertLess(metrics["rmse_xy_m"], 0.05)

    def test_no_laser_transform_is_refused_after_the_run(self):
        bag = os.path.join(self.dir.name, "no_mount.bag")
        rewrite_bag(self.bag, bag, drop=("/tf_static",))
        p, out = self.replay(bag, "no_mount", "--reference", "/reference")
        self.assertRefused(p, out, before_map=False)
        self.assertIn("601 without a laser transform", p.stderr)
        p, out = self.replay(bag, "mount_given", "--reference", "/reference", "--laser-pose",
                             "0.265,0,0")
        self.assertEqual(p.returncode, 0, p.stderr)


class RacingBagTest(unittest.TestCase):
    """sim_to_bag --race: a sweeping UST-10LX's scans, stamped with their first beam."""

    def test_swept_scans_carry_their_timing(self):
        import rosbag
        with tempfile.TemporaryDirectory() as d:
            for race, bag in ((True, os.path.join(d, "race.bag")),
                              (False, os.path.join(d, "plain.bag"))):
                run(TOOLS["sim_to_bag"], "--map", os.path.join(ROOT, "maps/raceway.yaml"),
                    "--out", bag, "--duration", "2", "--slip", "moderate",
                    *(["--race"] if race else []))
                scans, refs = [], {}
                with rosbag.Bag(bag) as b:
                    for topic, msg, t in b.read_messages(topics=["/scan", "/reference"]):
                        if topic == "/scan":
                            scans.append((msg, t))
                        else:
                            refs[msg.header.stamp.to_nsec()] = msg
                self.assertEqual(len(scans), 80 if race else 81)  # a sweep ends after 2 s
                for msg, t in scans:
                    stamp = msg.header.stamp.to_nsec()
                    self.assertAlmostEqual(msg.scan_time, 0.025, places=7)
                    self.assertEqual(stamp % 25000000, 0)  # on the 40 Hz schedule
                    self.assertIn(stamp, refs)  # the truth at the first beam's time
                    if race:
                        self.assertAlmostEqual(msg.time_increment, 0.025 / 1440, places=10)
                        self.assertEqual(t.to_nsec() - stamp, 20000000)  # written 4 ticks later
                    else:
                        self.assertEqual(msg.time_increment, 0.0)
                        self.assertEqual(t.to_nsec(), stamp)


if __name__ == "__main__":
    TOOLS["sim_to_bag"], TOOLS["mcl_replay"] = sys.argv[1], sys.argv[2]
    unittest.main(argv=sys.argv[:1])
