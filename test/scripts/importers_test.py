#!/usr/bin/env python3
"""Tests of the dataset importers and the map builder (python3 unittest).

scripts/carmen_to_bag.py, scripts/cmu_to_bag.py, scripts/cmu_map.py, scripts/build_map.py and
the scan overlay of imported data (scripts/plot_scan_overlay.py) on small inputs written here, and, when ../shared/data (relative to the project root) is
present, on the real Intel and CMU Wean datasets.

Run from anywhere: python3 test/scripts/importers_test.py
"""

import contextlib
import gzip
import importlib.util
import io
import json
import math
import os
import shutil
import tempfile
import time
import unittest

import genpy
import numpy as np
import rosbag
import yaml
from geometry_msgs.msg import PoseStamped, TransformStamped
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir,
                                     os.pardir))
SCRIPTS = os.path.join(ROOT, "scripts")
DATA = os.path.normpath(os.path.join(ROOT, os.pardir, "shared", "data"))
INTEL_LOG = os.path.join(DATA, "carmen", "intel-corrected.log.gz")
CMU_LOG = os.path.join(DATA, "cmu_wean", "robotdata1.log")
WEAN_MAP = os.path.join(DATA, "cmu_wean", "wean.dat.gz")
TOL = 1e-6


def load(name):
    """Imports scripts/NAME.py from its path.

    Args:
        name: the script's name without .py.

    Returns:
        The module object.
    """
    spec = importlib.util.spec_from_file_location(name, os.path.join(SCRIPTS, name + ".py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


carmen_to_bag = load("carmen_to_bag")
cmu_to_bag = load("cmu_to_bag")
cmu_map = load("cmu_map")
build_map = load("build_map")
plot_scan_overlay = load("plot_scan_overlay")
map_io = load("map_io")


def run_main(module, args):
    """Calls a script's main in-process with stdout and stderr captured.

    Args:
        module: the script module.
        args: its command-line arguments.

    Returns:
        (exit code, stdout text).
    """
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = module.main(args)
    return code, out.getvalue() + err.getvalue()


def yaw(q):
    """Yaw of a quaternion message (the test's own formula).

    Args:
        q: object with x, y, z, w.

    Returns:
        The yaw in radians.
    """
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def angle_diff(a, b):
    """The difference a - b wrapped to (-pi, pi].

    Args:
        a: angle in radians.
        b: angle in radians.

    Returns:
        The wrapped difference.
    """
    return math.atan2(math.sin(a - b), math.cos(a - b))


def forward(pose, distance, turn=0.0):
    """Moves a pose straight ahead and then turns it (the test's own SE(2) step).

    Args:
        pose: (x, y, theta).
        distance: metres along the heading.
        turn: radians added to the heading afterwards.

    Returns:
        The new (x, y, theta).
    """
    return (pose[0] + distance * math.cos(pose[2]), pose[1] + distance * math.sin(pose[2]),
            pose[2] + turn)


def read_bag(path):
    """Reads a whole bag.

    Args:
        path: the bag.

    Returns:
        (by_topic, record_times, headers): by_topic maps a topic to its messages in bag
        order, record_times is the list of record times in bag order (seconds), headers
        maps a topic to its connection header.
    """
    by_topic, times = {}, []
    with rosbag.Bag(path) as bag:
        headers = {c.topic: c.header for c in bag._get_connections()}
        for topic, msg, t in bag.read_messages():
            by_topic.setdefault(topic, []).append(msg)
            times.append(t.to_sec())
    return by_topic, times, headers


def pose_of(msg):
    """(x, y, yaw) of a PoseStamped or Odometry message.

    Args:
        msg: the message.

    Returns:
        The pose tuple.
    """
    p = msg.pose.pose if hasattr(msg.pose, "pose") else msg.pose
    return (p.position.x, p.position.y, yaw(p.orientation))


def read_pgm(path):
    """Reads a binary (P5) PGM.

    Args:
        path: the file.

    Returns:
        uint8 array [row, column].
    """
    with open(path, "rb") as f:
        data = f.read()
    fields = data.split(maxsplit=4)
    assert fields[0] == b"P5" and fields[3] == b"255", fields[:4]
    width, height = int(fields[1]), int(fields[2])
    return np.frombuffer(fields[4], dtype=np.uint8).reshape(height, width)


def scan_endpoint_fraction(bag_path, prefix):
    """Fraction of scan end points (at the reference poses) in or next to an occupied cell.

    Args:
        bag_path: bag with /scan, /reference and /tf_static.
        prefix: map_server pair written by build_map.

    Returns:
        The fraction in [0, 1].
    """
    topics, _, _ = read_bag(bag_path)
    with open(prefix + ".yaml") as f:
        meta = yaml.safe_load(f)
    occ = read_pgm(prefix + ".pgm")[::-1] == 0  # row = y
    near = occ.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            near[max(dy, 0):occ.shape[0] + min(dy, 0), max(dx, 0):occ.shape[1] + min(dx, 0)] |= \
                occ[max(-dy, 0):occ.shape[0] + min(-dy, 0), max(-dx, 0):occ.shape[1] + min(-dx, 0)]
    mount = topics["/tf_static"][0].transforms[0].transform
    m = (mount.translation.x, mount.translation.y, yaw(mount.rotation))
    res, (ox, oy) = meta["resolution"], meta["origin"][:2]
    total = good = 0
    for scan, ref in zip(topics["/scan"], topics["/reference"]):
        bx, by, bt = pose_of(ref)
        lx = bx + math.cos(bt) * m[0] - math.sin(bt) * m[1]
        ly = by + math.sin(bt) * m[0] + math.cos(bt) * m[1]
        r = np.asarray(scan.ranges)
        a = bt + m[2] + scan.angle_min + scan.angle_increment * np.arange(r.size)
        ok = np.isfinite(r)
        cx = np.floor((lx + r[ok] * np.cos(a[ok]) - ox) / res).astype(int)
        cy = np.floor((ly + r[ok] * np.sin(a[ok]) - oy) / res).astype(int)
        total += int(ok.sum())
        good += int(near[cy, cx].sum())
    return good / total


class TempDirTest(unittest.TestCase):
    """A test case with a temporary directory."""

    def setUp(self):
        """Creates the temporary directory."""
        self.tmp = tempfile.mkdtemp(prefix="importers_test_")

    def tearDown(self):
        """Removes the temporary directory."""
        shutil.rmtree(self.tmp, ignore_errors=True)

    def path(self, name):
        """A path in the temporary directory.

        Args:
            name: file name.

        Returns:
            The path.
        """
        return os.path.join(self.tmp, name)

    def write(self, name, text, gz=False):
        """Writes a text file in the temporary directory.

        Args:
            name: file name.
            text: contents.
            gz: gzip it.

        Returns:
            The path.
        """
        path = self.path(name)
        if gz:
            with gzip.open(path, "wt") as f:
                f.write(text)
        else:
            with open(path, "w") as f:
                f.write(text)
        return path

    def assertPose(self, actual, expected, msg=None):
        """Asserts two (x, y, theta) poses are equal within TOL.

        Args:
            actual: (x, y, theta).
            expected: (x, y, theta).
            msg: extra message.
        """
        self.assertAlmostEqual(actual[0], expected[0], delta=TOL, msg=msg)
        self.assertAlmostEqual(actual[1], expected[1], delta=TOL, msg=msg)
        self.assertAlmostEqual(angle_diff(actual[2], expected[2]), 0.0, delta=TOL, msg=msg)

    def assertStampOrder(self, topics, times):
        """Asserts strictly increasing /odom stamps and non-decreasing record times.

        Args:
            topics: messages by topic.
            times: record times in bag order.
        """
        stamps = [m.header.stamp.to_sec() for m in topics.get("/odom", [])]
        self.assertTrue(all(b > a for a, b in zip(stamps, stamps[1:])), stamps)
        self.assertTrue(all(b >= a for a, b in zip(times, times[1:])))


def flaser(ranges, pose, stamp):
    """A FLASER line.

    Args:
        ranges: the readings.
        pose: (x, y, theta), written as both the pose and the odometry fields.
        stamp: timestamp.

    Returns:
        The line.
    """
    p = " ".join(repr(float(v)) for v in pose)
    return (f"FLASER {len(ranges)} {' '.join(repr(float(r)) for r in ranges)} {p} {p} "
            f"{stamp!r} host {stamp!r}")


def odom(pose, stamp, tv=0.0, rv=0.0):
    """An ODOM line.

    Args:
        pose: (x, y, theta).
        stamp: timestamp.
        tv: translational velocity.
        rv: rotational velocity.

    Returns:
        The line.
    """
    return (f"ODOM {pose[0]!r} {pose[1]!r} {pose[2]!r} {tv!r} {rv!r} 0 {stamp!r} host "
            f"{stamp!r}")


class CarmenToBagTest(TempDirTest):
    """carmen_to_bag.py on synthetic logs."""

    HALF_PI = 0.5 * math.pi
    SCANS = [  # (ranges, reference pose, stamp)
        ([1.0, 50.0, 81.83, 2.5], (5.0, 5.0, 0.3), 11.0),
        ([0.5, 0.75, 49.99, 3.0], (-3.0, 2.0, -1.0), 12.2),
        ([2.0, 2.0, 2.0, 2.0], (4.0, -1.0, 2.0), 12.1),  # stamp not after the previous scan's
        ([1.5, 1.5, 60.0, 1.5], (0.5, 0.5, 0.0), 12.8),
    ]

    def log_text(self):
        """The synthetic Intel-like log.

        The raw odometry moves by known steps: forward 1 m, turn +pi/2, (scan, echo) forward
        1 m, a duplicate, forward 1 m stamped backwards, turn -pi/2, (scan, junk-stamp echo)
        forward 0.5 m, (scan with an older stamp, echo 0.5 mm off with a junk stamp) forward
        1 m, (scan stamped before the last ODOM).

        Returns:
            The log text.
        """
        s = self.SCANS
        p = (0.0, 0.0, 0.0)
        lines = ["# message formats defined: PARAM SYNC ODOM FLASER",
                 "PARAM robot_frontlaser_offset 0.12 nohost 0",
                 odom(p, 10.0, 0.1)]
        p = forward(p, 1.0)
        lines.append(odom(p, 10.5, 0.2))
        p = forward(p, 0.0, self.HALF_PI)
        lines += [odom(p, 11.0, 0.0, 0.3), "NEFF 12.5", flaser(*s[0])]
        p = s[0][1]  # re-anchored to the scan's pose
        lines.append(odom(p, 0.0))
        lines.append("NEFF 12.4")
        p = forward(p, 1.0)
        lines += [odom(p, 11.5, 0.5), odom(p, 11.5, 0.5)]
        p = forward(p, 1.0)
        lines.append(odom(p, 11.4, 0.5))
        p = forward(p, 0.0, -self.HALF_PI)
        lines += [odom(p, 12.0, 0.0, -0.4), flaser(*s[1])]
        p = s[1][1]
        lines.append(odom(p, 5.36))
        p = forward(p, 0.5)
        lines += [odom(p, 12.6, 0.25), flaser(*s[2])]
        p = (s[2][1][0] + 0.0005, s[2][1][1], s[2][1][2])
        lines.append(odom(p, 1e-42))
        p = forward(p, 1.0)
        lines += [odom(p, 13.0, 0.7), flaser(*s[3])]
        return "\n".join(lines) + "\n"

    # The integrated odometry the log must give: (stamp, pose, tv, rv).
    EXPECTED_ODOM = [
        (10.0, (0.0, 0.0, 0.0), 0.1, 0.0),
        (10.5, (1.0, 0.0, 0.0), 0.2, 0.0),
        (11.0, (1.0, 0.0, HALF_PI), 0.0, 0.3),  # the first scan's (replaces the 11.0 ODOM)
        (11.5, (1.0, 1.0, HALF_PI), 0.5, 0.0),  # the jump to the echo is not integrated
        (12.0, (1.0, 2.0, 0.0), 0.0, -0.4),  # includes the backward-stamped line's motion
        (12.2, (1.0, 2.0, 0.0), 0.0, -0.4),  # the second scan's
        (12.6, (1.5, 2.0, 0.0), 0.25, 0.0),
        # no message for the third scan (12.1 < 12.2); the 13.0 ODOM gives way to the
        # fourth scan's stamp 12.8 and its motion is in that message:
        (12.8, (2.5, 2.0, 0.0), 0.7, 0.0),
    ]

    def convert(self, log_path, *extra):
        """Runs carmen_to_bag and reads the bag back.

        Args:
            log_path: the log.
            *extra: extra command-line arguments.

        Returns:
            (topics, record times, connection headers, stdout).
        """
        bag = self.path("out.bag")
        code, out = run_main(carmen_to_bag, [log_path, bag] + list(extra))
        self.assertEqual(code, 0, out)
        topics, times, headers = read_bag(bag)
        return topics, times, headers, out

    def test_scans(self):
        """Scans: angles pi/n from -pi/2, metres, readings >= 50 m as +inf, stamps as given."""
        topics, _, _, _ = self.convert(self.write("a.log", self.log_text()))
        scans = topics["/scan"]
        self.assertEqual(len(scans), 4)
        for msg, (ranges, _, stamp) in zip(scans, self.SCANS):
            self.assertEqual(msg.header.frame_id, "laser")
            self.assertAlmostEqual(msg.header.stamp.to_sec(), stamp, delta=1e-9)
            self.assertAlmostEqual(msg.angle_min, -math.pi / 2, delta=1e-6)
            self.assertAlmostEqual(msg.angle_increment, math.pi / 4, delta=1e-6)
            self.assertAlmostEqual(msg.angle_max, -math.pi / 2 + 3 * math.pi / 4, delta=1e-6)
            self.assertEqual(msg.range_min, 0.0)
            self.assertEqual(msg.range_max, 50.0)
            self.assertEqual(msg.scan_time, 0.0)
            self.assertEqual(msg.time_increment, 0.0)
            expected = [r if r < 50.0 else math.inf for r in ranges]
            np.testing.assert_allclose(msg.ranges, expected, rtol=1e-6)
        self.assertEqual(list(scans[0].ranges[1:3]), [math.inf, math.inf])

    def test_reference_and_mount(self):
        """/reference is each FLASER's x y theta in map; the mount comes from PARAM."""
        topics, _, headers, _ = self.convert(self.write("a.log", self.log_text()))
        refs = topics["/reference"]
        self.assertEqual(len(refs), 4)
        for msg, (_, pose, stamp) in zip(refs, self.SCANS):
            self.assertEqual(msg.header.frame_id, "map")
            self.assertAlmostEqual(msg.header.stamp.to_sec(), stamp, delta=1e-9)
            self.assertPose(pose_of(msg), pose)
        tf = topics["/tf_static"]
        self.assertEqual(len(tf), 1)
        self.assertEqual(len(tf[0].transforms), 1)
        t = tf[0].transforms[0]
        self.assertEqual((t.header.frame_id, t.child_frame_id), ("base_link", "laser"))
        self.assertAlmostEqual(t.transform.translation.x, 0.12, delta=TOL)
        self.assertEqual(t.transform.translation.y, 0.0)
        self.assertAlmostEqual(yaw(t.transform.rotation), 0.0, delta=TOL)
        latching = headers["/tf_static"].get("latching")
        self.assertIn(latching, ("1", b"1"))
        topics, _, _, _ = self.convert(self.write("a.log", self.log_text()), "--laser-x", "0.3")
        self.assertAlmostEqual(topics["/tf_static"][0].transforms[0].transform.translation.x,
                               0.3, delta=TOL)

    def test_odometry_integration(self):
        """/odom: drift integrated over known motions, echoes skipped, stamps increasing."""
        topics, times, _, out = self.convert(self.write("a.log", self.log_text()))
        msgs = topics["/odom"]
        self.assertEqual(len(msgs), len(self.EXPECTED_ODOM),
                         [m.header.stamp.to_sec() for m in msgs])
        for msg, (stamp, pose, tv, rv) in zip(msgs, self.EXPECTED_ODOM):
            self.assertEqual((msg.header.frame_id, msg.child_frame_id), ("odom", "base_link"))
            self.assertAlmostEqual(msg.header.stamp.to_sec(), stamp, delta=1e-9)
            self.assertPose(pose_of(msg), pose, msg=f"at {stamp}")
            self.assertAlmostEqual(msg.twist.twist.linear.x, tv, delta=TOL)
            self.assertAlmostEqual(msg.twist.twist.angular.z, rv, delta=TOL)
        self.assertStampOrder(topics, times)
        self.assertEqual(times[0], 10.0)  # /tf_static at the first stamp
        self.assertRegex(out, r"scans: 4 \(1 with non-increasing stamps")
        self.assertRegex(out, r"odom lines: 12 \(echoes skipped: 3, junk stamps: 2,")

    def test_bag_order(self):
        """Record times follow the stamps, made non-decreasing; /tf_static comes first."""
        bag = self.path("out.bag")
        code, out = run_main(carmen_to_bag, [self.write("a.log", self.log_text()), bag])
        self.assertEqual(code, 0, out)
        with rosbag.Bag(bag) as b:
            entries = [(topic, msg.header.stamp.to_sec() if hasattr(msg, "header") else None,
                        t.to_sec()) for topic, msg, t in b.read_messages()]
        self.assertEqual(entries[0][0], "/tf_static")
        scans = [(s, t) for topic, s, t in entries if topic == "/scan"]
        self.assertEqual([s for s, _ in scans], [11.0, 12.2, 12.1, 12.8])
        self.assertEqual([t for _, t in scans], [11.0, 12.2, 12.6, 12.8])  # after /odom 12.6
        # Every scan's odometry comes right before it.
        for i, (topic, stamp, _) in enumerate(entries):
            if topic == "/scan" and stamp != 12.1:
                self.assertEqual(entries[i - 1][:2], ("/odom", stamp))

    def test_gzip_detected_by_magic(self):
        """A gzipped log gives the same bag, whatever its name."""
        plain, _, _, _ = self.convert(self.write("a.log", self.log_text()))
        for name in ("a.log.gz", "gzipped_without_suffix.log"):
            gz, _, _, _ = self.convert(self.write(name, self.log_text(), gz=True))
            self.assertEqual(sorted(gz), sorted(plain))
            for topic in plain:
                self.assertEqual([str(m) for m in gz[topic]], [str(m) for m in plain[topic]])

    def test_not_an_echo(self):
        """An ODOM after a scan that is 1 cm off the scan's pose is integrated as motion."""
        text = "\n".join([odom((0.0, 0.0, 0.0), 1.0), odom((1.0, 0.0, 0.0), 2.0),
                          flaser([1.0, 2.0], (3.0, 0.0, 0.0), 2.0),
                          odom((3.01, 0.0, 0.0), 3.0)]) + "\n"
        topics, _, _, out = self.convert(self.write("b.log", text))
        self.assertRegex(out, r"echoes skipped: 0")
        self.assertEqual([m.header.stamp.to_sec() for m in topics["/odom"]], [1.0, 2.0, 3.0])
        self.assertPose(pose_of(topics["/odom"][-1]), (3.01, 0.0, 0.0))
        self.assertAlmostEqual(topics["/scan"][0].angle_increment, math.pi / 2, delta=1e-7)
        self.assertAlmostEqual(topics["/tf_static"][0].transforms[0].transform.translation.x,
                               0.0, delta=TOL)

    def test_robotlaser1(self):
        """ROBOTLASER1: its own angles and maximum range, robot pose, laser mount."""
        robot = (2.0, 3.0, 0.5)
        mount = (0.2, 0.05, 0.1)
        c, s = math.cos(robot[2]), math.sin(robot[2])
        laser = (robot[0] + c * mount[0] - s * mount[1], robot[1] + s * mount[0] + c * mount[1],
                 robot[2] + mount[2])
        fields = (["ROBOTLASER1", "0", "-1.0", "2.0", "0.5", "20.0", "0.01", "0", "5"]
                  + ["1.0", "2.0", "20.0", "25.0", "3.0"] + ["5", "10", "20", "30", "40", "50"]
                  + [repr(v) for v in laser + robot] + ["0.3", "0.1", "0.5", "0.2", "0"]
                  + ["7.5", "host", "7.5"])
        text = "\n".join([odom((0.0, 0.0, 0.0), 7.0), " ".join(fields), odom(robot, 0.0),
                          odom(forward(robot, 1.0), 8.0)]) + "\n"
        topics, times, _, out = self.convert(self.write("r.log", text))
        scan = topics["/scan"][0]
        self.assertAlmostEqual(scan.angle_min, -1.0, delta=1e-7)
        self.assertAlmostEqual(scan.angle_increment, 0.5, delta=1e-7)
        self.assertAlmostEqual(scan.angle_max, 1.0, delta=1e-7)
        self.assertEqual(scan.range_max, 20.0)
        np.testing.assert_allclose(scan.ranges, [1.0, 2.0, math.inf, math.inf, 3.0])
        np.testing.assert_allclose(scan.intensities, [10, 20, 30, 40, 50])
        self.assertAlmostEqual(scan.header.stamp.to_sec(), 7.5, delta=1e-9)
        self.assertPose(pose_of(topics["/reference"][0]), robot)
        t = topics["/tf_static"][0].transforms[0].transform
        self.assertPose((t.translation.x, t.translation.y, yaw(t.rotation)), mount)
        self.assertRegex(out, r"echoes skipped: 1")
        odoms = [(m.header.stamp.to_sec(), pose_of(m)) for m in topics["/odom"]]
        self.assertEqual([o[0] for o in odoms], [7.0, 7.5, 8.0])
        self.assertPose(odoms[2][1], (1.0, 0.0, 0.0))  # forward 1 m from the start
        self.assertStampOrder(topics, times)

    def test_bad_input(self):
        """A truncated FLASER line is an error (exit code 2)."""
        code, out = run_main(carmen_to_bag, [self.write("bad.log", "FLASER 3 1.0 2.0\n"),
                                             self.path("x.bag")])
        self.assertEqual(code, 2)
        self.assertIn("line 1", out)


class CmuToBagTest(TempDirTest):
    """cmu_to_bag.py on a synthetic log."""

    def test_conversion(self):
        """Centimetres to metres, 180 beams at pi/180 from -pi/2, 8183 as +inf, no reference."""
        ranges = [100.0 + i for i in range(180)]
        ranges[7] = 8183.0
        ranges[100] = 5300.0  # beyond the default 50 m range_max

        def laser(x, y, th, ts):
            """An L record with the laser 25 cm ahead.

            Args:
                x: robot x [cm].
                y: robot y [cm].
                th: robot heading.
                ts: timestamp.

            Returns:
                The line.
            """
            xl, yl = x + 25.0 * math.cos(th), y + 25.0 * math.sin(th)
            return (f"L {x} {y} {th} {xl} {yl} {th} " + " ".join(f"{r:g}" for r in ranges)
                    + f" {ts}")

        text = "\n".join(["O 100 200 0.5 0.1", "O 150 200 0.5 0.2", laser(160, 200, 0.5, 0.25),
                          "O 170 210 0.6 0.3", laser(170, 210, 0.6, 0.3)]) + "\n"
        bag = self.path("cmu.bag")
        code, out = run_main(cmu_to_bag, [self.write("cmu.log", text), bag])
        self.assertEqual(code, 0, out)
        topics, times, _ = read_bag(bag)
        self.assertNotIn("/reference", topics)
        scans = topics["/scan"]
        self.assertEqual([m.header.stamp.to_sec() for m in scans], [0.25, 0.3])
        expected = [r / 100.0 if r < 5000.0 else math.inf for r in ranges]
        for m in scans:
            self.assertEqual(m.header.frame_id, "laser")
            self.assertEqual(len(m.ranges), 180)
            self.assertAlmostEqual(m.angle_min, -math.pi / 2, delta=1e-7)
            self.assertAlmostEqual(m.angle_increment, math.pi / 180, delta=1e-9)
            self.assertAlmostEqual(m.angle_max, -math.pi / 2 + 179 * math.pi / 180, delta=1e-6)
            self.assertEqual(m.range_max, 50.0)
            np.testing.assert_allclose(m.ranges, expected, rtol=1e-6)
        odoms = [(m.header.stamp.to_sec(), pose_of(m)) for m in topics["/odom"]]
        expected_odom = [(0.1, (1.0, 2.0, 0.5)), (0.2, (1.5, 2.0, 0.5)),
                         (0.25, (1.6, 2.0, 0.5)), (0.3, (1.7, 2.1, 0.6))]
        self.assertEqual([o[0] for o in odoms], [e[0] for e in expected_odom])
        for (_, actual), (_, pose) in zip(odoms, expected_odom):
            self.assertPose(actual, pose)
        t = topics["/tf_static"][0].transforms[0]
        self.assertEqual((t.header.frame_id, t.child_frame_id), ("base_link", "laser"))
        self.assertAlmostEqual(t.transform.translation.x, 0.25, delta=TOL)
        self.assertTrue(all(b >= a for a, b in zip(times, times[1:])))
        self.assertRegex(out, r"scans: 2 .*odom records: 3")

    def test_bad_record(self):
        """An L record with too few ranges is an error (exit code 2)."""
        code, out = run_main(cmu_to_bag, [self.write("bad.log", "L 1 2 3 4 5 6 7 8\n"),
                                          self.path("x.bag")])
        self.assertEqual(code, 2)
        self.assertIn("line 1", out)


class CmuMapTest(TempDirTest):
    """cmu_map.py on a tiny BeeSoft map."""

    DAT = ("robot_specifications->global_mapsize_x  300\n"
           "robot_specifications->global_mapsize_y  200\n"
           "robot_specifications->resolution 10\n"
           "robot_specifications->autoshifted_x 0\n"
           "robot_specifications->autoshifted_y 0\n\n"
           "global_map[0]: 2 3\n"  # size_y size_x; then x-major: one line per x
           "-1.000 1.000\n"
           "0.000 0.500\n"
           "0.800 0.250\n")

    def test_conversion(self):
        """Cell (x, y) lands at PGM row size_y-1-y, column x; pixel = 255 * value; -1 -> 205."""
        for gz in (False, True):
            prefix = self.path("wean")
            code, out = run_main(cmu_map, [self.write("m.dat", self.DAT, gz=gz), prefix])
            self.assertEqual(code, 0, out)
            img = read_pgm(prefix + ".pgm")
            np.testing.assert_array_equal(img, [[255, 128, 64], [205, 0, 204]])
            with open(prefix + ".yaml") as f:
                meta = yaml.safe_load(f)
            self.assertEqual(meta["image"], "wean.pgm")
            self.assertAlmostEqual(meta["resolution"], 0.1)
            self.assertEqual(meta["origin"], [0.0, 0.0, 0.0])
            self.assertEqual(meta["negate"], 0)
            self.assertEqual(meta["occupied_thresh"], 0.65)
            self.assertEqual(meta["free_thresh"], 0.196)

    def test_bad_size(self):
        """A map with fewer values than its size line says is an error."""
        code, _ = run_main(cmu_map, [self.write("m.dat", self.DAT[:-6]), self.path("w")])
        self.assertEqual(code, 2)


def room_ranges(origin, angles, box):
    """Analytic ranges from a point inside an axis-aligned box to its walls.

    Args:
        origin: (x, y) inside the box.
        angles: beam directions [rad].
        box: (xmin, ymin, xmax, ymax).

    Returns:
        Array of ranges.
    """
    c, s = np.cos(angles), np.sin(angles)
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(c > 0, (box[2] - origin[0]) / c, (box[0] - origin[0]) / c)
        ty = np.where(s > 0, (box[3] - origin[1]) / s, (box[1] - origin[1]) / s)
    tx = np.where(np.abs(c) < 1e-12, np.inf, tx)
    ty = np.where(np.abs(s) < 1e-12, np.inf, ty)
    return np.minimum(tx, ty)


def write_room_bag(path, box, poses, mount, beams):
    """Writes a bag of a box-shaped room scanned from known poses.

    Args:
        path: the bag.
        box: (xmin, ymin, xmax, ymax).
        poses: base_link poses (x, y, theta), one scan each.
        mount: (x, y) of the laser in base_link (no rotation).
        beams: beams per 360-degree scan.
    """

    def stamp_of(t):
        """genpy.Time of seconds.

        Args:
            t: seconds.

        Returns:
            genpy.Time.
        """
        return genpy.Time.from_sec(t)

    def pose_msg(t, pose):
        """A PoseStamped in map.

        Args:
            t: stamp [s].
            pose: (x, y, theta).

        Returns:
            The message.
        """
        m = PoseStamped()
        m.header.stamp = stamp_of(t)
        m.header.frame_id = "map"
        m.pose.position.x, m.pose.position.y = pose[0], pose[1]
        m.pose.orientation.z, m.pose.orientation.w = math.sin(pose[2] / 2), math.cos(pose[2] / 2)
        return m

    def scan_msg(t, ranges):
        """A 360-degree LaserScan.

        Args:
            t: stamp [s].
            ranges: the readings.

        Returns:
            The message.
        """
        m = LaserScan()
        m.header.stamp = stamp_of(t)
        m.header.frame_id = "laser"
        m.angle_min = -math.pi
        m.angle_increment = 2 * math.pi / beams
        m.angle_max = m.angle_min + (beams - 1) * m.angle_increment
        m.range_min, m.range_max = 0.0, 30.0
        m.ranges = list(ranges)
        return m

    with rosbag.Bag(path, "w") as bag:
        tf = TransformStamped()
        tf.header.stamp = stamp_of(1.0)
        tf.header.frame_id, tf.child_frame_id = "base_link", "laser"
        tf.transform.translation.x, tf.transform.translation.y = mount
        tf.transform.rotation.w = 1.0
        bag.write("/tf_static", TFMessage(transforms=[tf]), stamp_of(1.0))
        angles_local = -math.pi + 2 * math.pi / beams * np.arange(beams)
        t = 1.0
        for pose in poses:
            lx = pose[0] + math.cos(pose[2]) * mount[0] - math.sin(pose[2]) * mount[1]
            ly = pose[1] + math.sin(pose[2]) * mount[0] + math.cos(pose[2]) * mount[1]
            ranges = room_ranges((lx, ly), pose[2] + angles_local, box)
            ranges[::97] = math.inf  # no returns: must not touch the map
            bag.write("/scan", scan_msg(t, ranges), stamp_of(t))
            bag.write("/reference", pose_msg(t, pose), stamp_of(t))
            t += 1.0


class BuildMapTest(TempDirTest):
    """build_map.py on synthetic bags."""

    BOX = (-3.01, -2.02, 4.03, 3.07)
    RES = 0.05

    def test_traversal(self):
        """The traversal visits exactly the cells a segment passes through."""
        line, cx, cy = build_map.traverse_cells(np.array([0.5, 3.2]), np.array([0.5, 3.7]),
                                                np.array([2.5, 3.9]), np.array([1.5, 3.1]))
        self.assertEqual(sorted(zip(cx[line == 0], cy[line == 0])),
                         [(0, 0), (1, 0), (1, 1), (2, 1)])
        self.assertEqual(list(zip(cx[line == 1], cy[line == 1])), [(3, 3)])
        rng = np.random.default_rng(3)
        n = 300
        u0, v0 = rng.uniform(-20, 20, n), rng.uniform(-20, 20, n)
        length = rng.uniform(0, 30, n)
        angle = rng.uniform(-math.pi, math.pi, n)
        angle[:8] = np.arange(8) * math.pi / 4  # axis-aligned and diagonal beams too
        u1, v1 = u0 + length * np.cos(angle), v0 + length * np.sin(angle)
        line, cx, cy = build_map.traverse_cells(u0, v0, u1, v1)
        for i in range(n):
            cells = set(zip(cx[line == i].tolist(), cy[line == i].tolist()))
            expected_count = (1 + abs(math.floor(u1[i]) - math.floor(u0[i]))
                              + abs(math.floor(v1[i]) - math.floor(v0[i])))
            self.assertEqual(int(np.sum(line == i)), expected_count)
            self.assertEqual(len(cells), expected_count)  # no cell twice
            # Every cell under densely sampled points of the segment is visited ...
            t = np.linspace(0.0, 1.0, 20000)
            sampled = set(zip(np.floor(u0[i] + t * (u1[i] - u0[i])).astype(int).tolist(),
                              np.floor(v0[i] + t * (v1[i] - v0[i])).astype(int).tolist()))
            self.assertTrue(sampled <= cells, sampled - cells)
            # ... and every visited cell's square meets the segment (Liang-Barsky clip).
            for x, y in cells:
                lo, hi = 0.0, 1.0
                for p0, d, c0 in ((u0[i], u1[i] - u0[i], x), (v0[i], v1[i] - v0[i], y)):
                    if abs(d) < 1e-12:
                        self.assertTrue(c0 - 1e-9 <= p0 <= c0 + 1 + 1e-9)
                        continue
                    ta, tb = sorted(((c0 - p0) / d, (c0 + 1 - p0) / d))
                    lo, hi = max(lo, ta), min(hi, tb)
                self.assertLessEqual(lo, hi + 1e-9, (i, x, y))

    def build(self, bag, *extra):
        """Runs build_map and loads its output.

        Args:
            bag: the bag.
            *extra: extra arguments.

        Returns:
            (image with row = y, yaml dict, stdout).
        """
        prefix = self.path("map")
        code, out = run_main(build_map, [bag, prefix, "--margin", "1.0"] + list(extra))
        self.assertEqual(code, 0, out)
        with open(prefix + ".yaml") as f:
            meta = yaml.safe_load(f)
        self.assertEqual(meta["image"], "map.pgm")
        self.assertEqual(meta["mode"], "trinary")
        return read_pgm(prefix + ".pgm")[::-1], meta, out

    def test_square_room(self):
        """Walls occupied where they are (within a cell), interior free, outside unknown."""
        bag = self.path("room.bag")
        poses = [(0.0, 0.0, 0.0), (1.5, 1.0, 2.0), (-1.5, -1.0, -2.5), (2.5, -1.0, 1.0)]
        write_room_bag(bag, self.BOX, poses, (0.2, 0.0), 1440)
        img, meta, out = self.build(bag)
        self.assertRegex(out, r"scans used 4 \(without a pose: 0\)")
        self.assertIn("mount x 0.200", out)
        res, (ox, oy) = meta["resolution"], meta["origin"][:2]
        self.assertEqual(res, self.RES)
        xmin, ymin, xmax, ymax = self.BOX
        # The map covers the room plus the margin, and no more than a cell beyond.
        self.assertLessEqual(ox, xmin - 1.0 + 1e-9)
        self.assertLessEqual(oy, ymin - 1.0 + 1e-9)
        self.assertGreater(ox, xmin - 1.0 - res)
        self.assertGreater(oy, ymin - 1.0 - res)
        self.assertGreaterEqual(ox + img.shape[1] * res, xmax + 1.0 - 1e-9)
        self.assertGreaterEqual(oy + img.shape[0] * res, ymax + 1.0 - 1e-9)
        self.assertAlmostEqual(ox / res, round(ox / res), delta=1e-6)
        cy, cx = np.mgrid[0:img.shape[0], 0:img.shape[1]]
        px, py = ox + (cx + 0.5) * res, oy + (cy + 0.5) * res  # cell centres
        inside_x = np.minimum(px - xmin, xmax - px)
        inside_y = np.minimum(py - ymin, ymax - py)
        depth = np.minimum(inside_x, inside_y)  # > 0 inside: distance to the nearest wall
        wall_dist = np.where(depth >= 0, depth,
                             np.hypot(np.maximum(-inside_x, 0), np.maximum(-inside_y, 0)))
        occupied = img == build_map.OCCUPIED
        self.assertGreater(int(occupied.sum()), 400)
        # Every occupied cell is within one cell of a wall.
        stray = occupied & (wall_dist > 1.5 * res)
        self.assertEqual(int(stray.sum()), 0, np.argwhere(stray)[:5])
        # Points along the walls are in or next to an occupied cell.
        near = np.zeros_like(occupied)
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                near |= np.roll(np.roll(occupied, dy, 0), dx, 1)
        hits, total = 0, 0
        for t in np.linspace(0.02, 0.98, 200):
            for x, y in ((xmin + t * (xmax - xmin), ymin), (xmin + t * (xmax - xmin), ymax),
                         (xmin, ymin + t * (ymax - ymin)), (xmax, ymin + t * (ymax - ymin))):
                total += 1
                hits += bool(near[int(math.floor((y - oy) / res)),
                                  int(math.floor((x - ox) / res))])
        self.assertGreaterEqual(hits / total, 0.98)
        # Interior (more than 2 cells from the walls) free; outside (2 cells out) unknown.
        self.assertGreater(np.mean(img[depth > 2 * res] == build_map.FREE), 0.995)
        self.assertTrue(np.all(img[depth < -2 * res] == build_map.UNKNOWN))

    def test_pose_matching(self):
        """A scan takes the nearest reference within 50 ms; without one it is skipped."""
        bag = self.path("match.bag")
        with rosbag.Bag(bag, "w") as b:
            for t, ref_t, x in ((5.0, 5.03, 0.0), (6.0, 6.2, 10.0)):
                m = LaserScan()
                m.header.stamp = genpy.Time.from_sec(t)
                m.header.frame_id = "laser"
                m.angle_min, m.angle_increment, m.range_max = 0.0, 0.5 * math.pi, 10.0
                m.ranges = [1.0, 1.0]  # end points at (x + 1, 0) and (x, 1)
                b.write("/scan", m, m.header.stamp)
                ref = PoseStamped()
                ref.header.stamp = genpy.Time.from_sec(ref_t)
                ref.pose.position.x = x
                ref.pose.orientation.w = 1.0
                b.write("/reference", ref, ref.header.stamp)
        img, meta, out = self.build(bag, "--margin", "0.5")
        self.assertRegex(out, r"scans used 1 \(without a pose: 1\)")
        res, (ox, oy) = meta["resolution"], meta["origin"][:2]
        occ = [(ox + (j + 0.5) * res, oy + (i + 0.5) * res)
               for i, j in np.argwhere(img == build_map.OCCUPIED)]
        self.assertEqual(len(occ), 2, occ)
        for (x, y), (ex, ey) in zip(sorted(occ), [(0.0, 1.0), (1.0, 0.0)]):
            self.assertLessEqual(max(abs(x - ex), abs(y - ey)), res)

    def test_inf_clear(self):
        """Beams without a return clear only with --inf-clear, and only that far."""
        bag = self.path("inf.bag")
        with rosbag.Bag(bag, "w") as b:
            m = LaserScan()
            m.header.stamp = genpy.Time(5, 0)
            m.header.frame_id = "laser"
            m.angle_min, m.angle_increment = -math.pi, 2 * math.pi / 720
            m.range_max = 10.0
            m.ranges = [math.inf] * 360 + [12.0] * 360  # 12 m >= range_max: no return either
            b.write("/scan", m, m.header.stamp)
            ref = PoseStamped()
            ref.header.stamp = m.header.stamp
            ref.pose.orientation.w = 1.0
            b.write("/reference", ref, m.header.stamp)
        img, meta, out = self.build(bag, "--inf-clear", "1.5")
        self.assertIn("no /tf_static", out)
        res, (ox, oy) = meta["resolution"], meta["origin"][:2]
        cy, cx = np.mgrid[0:img.shape[0], 0:img.shape[1]]
        r = np.hypot(ox + (cx + 0.5) * res, oy + (cy + 0.5) * res)
        self.assertFalse(np.any(img == build_map.OCCUPIED))
        self.assertGreater(np.mean(img[r < 1.3] == build_map.FREE), 0.99)
        self.assertTrue(np.all(img[r > 1.6] == build_map.UNKNOWN))
        img, _, _ = self.build(bag)
        self.assertTrue(np.all(img == build_map.UNKNOWN))

class PlotScanOverlayTest(TempDirTest):
    """plot_scan_overlay.py: its geometry, and the agreement on a synthetic room."""

    BOX = (-3.0, -2.0, 4.0, 3.0)
    RES = 0.05

    def test_dilate(self):
        mask = np.zeros((9, 9), dtype=bool)
        mask[4, 4] = True
        near = map_io.dilate(mask, 2.0)
        self.assertEqual(int(near.sum()), 13)  # the disk of radius 2 cells
        self.assertTrue(near[4, 6] and near[2, 4] and near[5, 5])
        self.assertFalse(near[6, 6] or near[4, 7])
        mask[0, 0] = True  # at the border: no wrap-around
        near = map_io.dilate(mask, 2.0)
        self.assertFalse(near[8, 8] or near[0, 8])

    def test_cells_and_agreement(self):
        near = np.zeros((4, 6), dtype=bool)  # 4 rows: row 0 is the top, y in [2.0, 2.5)
        near[0, 1] = True
        origin, res = (1.0, 0.5), 0.5
        pts = np.array([[1.6, 2.4], [1.6, 0.6], [0.9, 2.4], [1.6, 2.6]])
        row, col = plot_scan_overlay.world_to_cell(pts, res, origin, 4)
        self.assertEqual(list(row), [0, 3, 0, -1])
        self.assertEqual(list(col), [1, 1, -1, 1])
        ok = plot_scan_overlay.agreement_mask(pts, near, res, origin)
        self.assertEqual(list(ok), [True, False, False, False])  # outside the map: no

    def test_tum_and_interpolation(self):
        lines = ["# t x y z qx qy qz qw"]
        for t, x, y, th in ((11.0, 1.0, 0.0, -3.0), (10.0, 0.0, 0.0, 3.0)):
            lines.append(f"{t} {x} {y} 0 0 0 {math.sin(th / 2)} {math.cos(th / 2)}")
        t, poses = plot_scan_overlay.read_tum(self.write("e.tum", "\n".join(lines) + "\n"))
        self.assertEqual(list(t), [10.0, 11.0])  # sorted
        self.assertAlmostEqual(poses[0, 2], 3.0, delta=TOL)
        x, y, th = plot_scan_overlay.interpolate_pose(t, poses, 10.5, 0.6)
        self.assertAlmostEqual(x, 0.5, delta=TOL)
        self.assertAlmostEqual(angle_diff(th, math.pi), 0.0, delta=TOL)  # across +-pi
        self.assertPose(plot_scan_overlay.interpolate_pose(t, poses, 9.8, 0.5), poses[0])
        self.assertPose(plot_scan_overlay.interpolate_pose(t, poses, 11.3, 0.5), poses[1])
        self.assertIsNone(plot_scan_overlay.interpolate_pose(t, poses, 11.6, 0.5))

    def test_endpoints(self):
        ranges = [1.0, math.inf, 2.0, 0.05, 30.0, float("nan")]
        pts = plot_scan_overlay.scan_endpoints((1.0, 2.0, math.pi / 2), (0.5, 0.0, 0.0), ranges,
                                               0.0, math.pi / 2, 0.1, 30.0)
        # laser at (1, 2.5) facing +y: beam 0 along +y, beam 2 along -y; the rest dropped
        np.testing.assert_allclose(pts, [[1.0, 3.5], [1.0, 0.5]], atol=TOL)

    def room_map(self):
        """Writes the room's walls as a map_server map.

        Returns:
            The map's yaml.
        """
        ox, oy = self.BOX[0] - 0.5, self.BOX[1] - 0.5
        w = int(round((self.BOX[2] - self.BOX[0] + 1.0) / self.RES))
        h = int(round((self.BOX[3] - self.BOX[1] + 1.0) / self.RES))
        xs = ox + (np.arange(w) + 0.5) * self.RES
        ys = oy + (np.arange(h)[::-1] + 0.5) * self.RES  # row 0 at the top
        gx, gy = np.meshgrid(xs, ys)
        inside = ((gx > self.BOX[0]) & (gx < self.BOX[2]) & (gy > self.BOX[1]) &
                  (gy < self.BOX[3]))
        dist = np.minimum.reduce([np.abs(gx - self.BOX[0]), np.abs(gx - self.BOX[2]),
                                  np.abs(gy - self.BOX[1]), np.abs(gy - self.BOX[3])])
        pixels = np.where(inside, 254, 205).astype(np.uint8)
        pixels[dist < self.RES] = 0
        map_io.write_map(self.path("room"), pixels, self.RES, (ox, oy, 0.0))
        return self.path("room.yaml")

    def test_room(self):
        poses = [(0.0, 0.0, 0.0), (0.5, 0.2, 0.4), (1.0, 0.5, 1.2), (1.5, 0.3, 2.5)]
        bag = self.path("room.bag")
        write_room_bag(bag, self.BOX, poses, (0.3, 0.1), 90)
        map_yaml = self.room_map()

        def agreement(shift, extra=()):
            """Runs the script with the true poses shifted by SHIFT in x and y.

            Args:
                shift: [m].
                extra: more arguments.

            Returns:
                The agreement it reports.
            """
            tum = "".join(f"{1.0 + i} {p[0] + shift} {p[1] + shift} 0 0 0 {math.sin(p[2] / 2)} "
                          f"{math.cos(p[2] / 2)}\n" for i, p in enumerate(poses))
            png = self.path(f"o{shift}.png")
            code, text = run_main(plot_scan_overlay, [
                "--bag", bag, "--map", map_yaml, "--estimate", self.write("e.tum", tum),
                "--out", png, "--every", "1", "--dpi", "40", *extra])
            self.assertEqual(code, 0, text)
            self.assertGreater(os.path.getsize(png), 1000)
            result = json.loads(next(l for l in text.splitlines() if l.startswith("{")))
            self.assertEqual(result["scans"], len(poses))
            return result["agreement"]

        self.assertGreater(agreement(0.0), 0.99)
        self.assertLess(agreement(0.4), 0.2)
        # a wrong --laser-offset (instead of the bag's 0.3, 0.1) lowers it too
        self.assertLess(agreement(0.0, ["--laser-offset=-0.3,0,0"]), 0.5)


@unittest.skipUnless(os.path.isdir(DATA), f"{DATA} is absent: real-data tests skipped")
class RealDataTest(TempDirTest):
    """The importers and the map builder on the shared datasets."""

    @unittest.skipUnless(os.path.exists(INTEL_LOG), f"{INTEL_LOG} is absent")
    def test_intel(self):
        """Intel: the README's counts, drifting odometry, a sharp map in well under 60 s."""
        bag = self.path("intel.bag")
        code, out = run_main(carmen_to_bag, [INTEL_LOG, bag])
        self.assertEqual(code, 0, out)
        self.assertRegex(out, r"scans: 910 \(4 with non-increasing stamps")
        self.assertRegex(out, r"odom lines: 14541 \(echoes skipped: 910, junk stamps: 69,")
        topics, times, _ = read_bag(bag)
        self.assertEqual(len(topics["/scan"]), 910)
        self.assertEqual(len(topics["/reference"]), 910)
        self.assertStampOrder(topics, times)
        scan = topics["/scan"][0]
        self.assertEqual(len(scan.ranges), 180)
        self.assertAlmostEqual(scan.angle_increment, math.pi / 180, delta=1e-9)
        self.assertEqual(sum(np.isinf(s.ranges).sum() for s in topics["/scan"]), 4172)
        # Odometry at every scan with an increasing stamp; it drifts away from the reference
        # over the run while following it from scan to scan.
        odom = {m.header.stamp.to_sec(): pose_of(m) for m in topics["/odom"]}
        pairs = [(odom[r.header.stamp.to_sec()], pose_of(r)) for r in topics["/reference"]
                 if r.header.stamp.to_sec() in odom]
        self.assertEqual(len(pairs), 906)
        errors = [math.hypot(o[0] - r[0], o[1] - r[1]) for o, r in pairs]
        self.assertLess(errors[0], 0.2)
        self.assertGreater(max(errors), 10.0)
        step_err = []
        for (o0, r0), (o1, r1) in zip(pairs, pairs[1:]):
            do = math.hypot(o1[0] - o0[0], o1[1] - o0[1])
            dr = math.hypot(r1[0] - r0[0], r1[1] - r0[1])
            step_err.append(abs(do - dr))
        self.assertLess(float(np.median(step_err)), 0.05)
        start = time.monotonic()
        prefix = self.path("intel")
        code, out = run_main(build_map, [bag, prefix])
        elapsed = time.monotonic() - start
        self.assertEqual(code, 0, out)
        self.assertLess(elapsed, 60.0)
        fraction = scan_endpoint_fraction(bag, prefix)
        self.assertGreater(fraction, 0.9, f"{fraction:.3f} of the end points near a wall")

    @unittest.skipUnless(os.path.exists(CMU_LOG), f"{CMU_LOG} is absent")
    def test_cmu_log(self):
        """robotdata1.log: 713 scans, 1505 odometry records (+ one per scan)."""
        bag = self.path("cmu.bag")
        code, out = run_main(cmu_to_bag, [CMU_LOG, bag])
        self.assertEqual(code, 0, out)
        self.assertRegex(out, r"scans: 713 \(0 with non-increasing stamps\); odom records: 1505")
        topics, times, _ = read_bag(bag)
        self.assertEqual(len(topics["/scan"]), 713)
        self.assertEqual(len(topics["/odom"]), 1505 + 713)
        self.assertNotIn("/reference", topics)
        self.assertStampOrder(topics, times)
        self.assertTrue(all(len(s.ranges) == 180 for s in topics["/scan"]))

    @unittest.skipUnless(os.path.exists(WEAN_MAP), f"{WEAN_MAP} is absent")
    def test_wean_map(self):
        """wean.dat: 800 x 800 at 0.1 m; cell (x = line, y = column) at PGM row 799 - y."""
        prefix = self.path("wean")
        code, out = run_main(cmu_map, [WEAN_MAP, prefix])
        self.assertEqual(code, 0, out)
        img = read_pgm(prefix + ".pgm")
        self.assertEqual(img.shape, (800, 800))
        with gzip.open(WEAN_MAP, "rt") as f:
            lines = f.read().splitlines()
        start = next(i for i, l in enumerate(lines) if l.startswith("global_map[0]:")) + 1
        rng = np.random.default_rng(5)
        checked = 0
        for x in rng.integers(0, 800, 40):
            values = lines[start + x].split()
            self.assertEqual(len(values), 800)
            for y in range(0, 800, 7):
                v = float(values[y])
                expected = 205 if v < 0 else int(np.rint(255 * v))
                self.assertEqual(img[799 - y, x], expected)
                checked += v >= 0
        self.assertGreater(checked, 100)
        self.assertGreaterEqual(int((img == 205).sum()), 466143)


if __name__ == "__main__":
    unittest.main()
