#!/usr/bin/env python3
"""Tests of scripts/mcl_report.py on synthetic evaluator CSVs (python3 unittest).

Run from anywhere: python3 test/scripts/mcl_report_test.py
"""

import contextlib
import importlib.util
import io
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import unittest

import numpy as np

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, os.pardir,
                      "scripts", "mcl_report.py")
SCRIPT = os.path.normpath(SCRIPT)
COLUMNS = ("t,stamp,gt_x,gt_y,gt_theta,est_x,est_y,est_theta,odom_x,odom_y,odom_theta,"
           "err_x,err_y,err_theta,err_xy,along_track,cross_track,ess,particles,update_ms"
           ).split(",")
STAMP0 = 1700000000.25  # absolute ROS time of the first row
TOL_M = 6e-5  # summary values are rounded to 4 decimals
TOL_RAD = 6e-6  # radians are rounded to 5


def load_module():
    """Imports mcl_report.py from its path.

    Returns:
        The module object.
    """
    spec = importlib.util.spec_from_file_location("mcl_report", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


mcl_report = load_module()


def wrap(a):
    """Wraps angles to (-pi, pi] (independently of the module under test).

    Args:
        a: angle(s) in radians.

    Returns:
        The wrapped angle(s).
    """
    return -np.mod(-np.asarray(a, dtype=float) + math.pi, 2 * math.pi) + math.pi


def run_main(args):
    """Calls mcl_report.main in-process with its stdout and stderr captured.

    Args:
        args: the command-line arguments.

    Returns:
        The exit code.
    """
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        return mcl_report.main(args)


def percentile_linear(values, q):
    """Percentile with linear interpolation between order statistics (numpy's default).

    Args:
        values: a sequence of numbers.
        q: the percentile in [0, 100].

    Returns:
        The percentile.
    """
    v = sorted(values)
    pos = q / 100.0 * (len(v) - 1)
    lo = int(math.floor(pos))
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (pos - lo) * (v[hi] - v[lo])


def circle_gt(t):
    """A ground-truth trajectory: a counterclockwise circle of radius 3 m around (4, 4).

    Args:
        t: times [s].

    Returns:
        (x, y, theta) arrays.
    """
    phase = 0.3 * t
    return 4 + 3 * np.cos(phase), 4 + 3 * np.sin(phase), wrap(phase + math.pi / 2)


def make_run(t, err_x, err_y, err_theta, odom=None, ess=None, particles=None,
             update_ms=None):
    """Builds the columns of an evaluator CSV from ground truth and a known error series.

    Args:
        t: times [s].
        err_x, err_y, err_theta: the estimate's error per row.
        odom: optional (x, y, theta) odometry arrays (NaN if None).
        ess, particles, update_ms: optional arrays (defaults: a plausible series).

    Returns:
        A dict of column name -> numpy array.
    """
    n = len(t)
    gt = circle_gt(t)
    c, s = np.cos(gt[2]), np.sin(gt[2])
    nan = np.full(n, np.nan)
    odom = odom if odom is not None else (nan, nan, nan)
    return {
        "t": t, "stamp": STAMP0 + t,
        "gt_x": gt[0], "gt_y": gt[1], "gt_theta": gt[2],
        "est_x": gt[0] + err_x, "est_y": gt[1] + err_y, "est_theta": wrap(gt[2] + err_theta),
        "odom_x": odom[0], "odom_y": odom[1], "odom_theta": odom[2],
        "err_x": err_x, "err_y": err_y, "err_theta": err_theta,
        "err_xy": np.hypot(err_x, err_y),
        "along_track": c * err_x + s * err_y, "cross_track": -s * err_x + c * err_y,
        "ess": ess if ess is not None else 500 + 100 * np.sin(t),
        "particles": particles if particles is not None else np.full(n, 1000.0),
        "update_ms": update_ms if update_ms is not None else 2.0 + 0.1 * np.cos(t),
    }


def write_csv(path, cols, columns=COLUMNS):
    """Writes an evaluator CSV.

    Args:
        path: the file to write.
        cols: a dict of column name -> array (ignored for a header-only file).
        columns: the header to write.
    """
    n = len(cols[columns[0]]) if cols else 0
    with open(path, "w") as f:
        f.write(",".join(columns) + "\n")
        for i in range(n):
            f.write(",".join(repr(float(cols[c][i])) for c in columns) + "\n")


def times(n=101, dt=0.1):
    """Row times k * dt, computed as k / (1 / dt) so that e.g. t[20] is exactly 2.0.

    Args:
        n: number of rows.
        dt: the sample period [s].

    Returns:
        A numpy array of times [s].
    """
    return np.arange(n) / round(1.0 / dt)


def converging_errors(t):
    """Large errors before 2 s (with a short 0.5 s good spell), then small deterministic ones.

    Args:
        t: times [s].

    Returns:
        (err_x, err_y, err_theta) arrays.
    """
    k = np.arange(len(t))
    ex = 0.03 * np.sin(0.9 * k)
    ey = 0.02 * np.cos(1.3 * k)
    eth = 0.01 * np.sin(0.7 * k) + 0.005
    big = (t < 2.0) & ~((t >= 0.5) & (t <= 1.0))
    ex = np.where(big, 0.5, ex)
    ey = np.where(big, 0.0, ey)
    eth = np.where(big, -0.2, eth)
    return ex, ey, eth


MAP_ODOM = (2.0, -1.0, 0.7)  # the true odom frame in the map frame


def odom_run(drift):
    """A converging run whose odometry is ground truth in MAP_ODOM plus a growing drift.

    The first three rows have no odometry, so the alignment must use row 3; the drift (in the
    odom frame) grows linearly from 0 at row 3 to `drift` at the last row.

    Args:
        drift: (dx, dy) [m], added to the odometry position in the odom frame.

    Returns:
        A dict of column name -> numpy array, as make_run.
    """
    t = times()
    gx, gy, gth = circle_gt(t)
    ix, iy, ith = mcl_report.se2_inverse(MAP_ODOM)
    c, s = math.cos(ith), math.sin(ith)
    ox, oy, oth = ix + c * gx - s * gy, iy + s * gx + c * gy, wrap(ith + gth)
    ramp = np.clip((t - t[3]) / (t[-1] - t[3]), 0.0, 1.0)
    ox, oy = ox + drift[0] * ramp, oy + drift[1] * ramp
    for a in (ox, oy, oth):
        a[:3] = np.nan
    return make_run(t, *converging_errors(t), odom=(ox, oy, oth))


class ReportTestCase(unittest.TestCase):
    """Common set-up: a temporary directory."""

    def setUp(self):
        """Creates the temporary directory."""
        self._tmp = tempfile.TemporaryDirectory()
        self.tmp = self._tmp.name

    def tearDown(self):
        """Removes the temporary directory."""
        self._tmp.cleanup()

    def csv(self, name, cols, columns=COLUMNS):
        """Writes a CSV into the temporary directory and returns its path."""
        path = os.path.join(self.tmp, name + ".csv")
        write_csv(path, cols, columns)
        return path

    def summary_of(self, cols, xy=0.10, yaw=0.05, hold=1.0):
        """Writes cols to a CSV, loads it back and summarises it."""
        data = mcl_report.load_run(self.csv("run", cols))
        return mcl_report.summarize(data, xy, yaw, hold)


class StatisticsTest(ReportTestCase):
    """Error statistics and convergence."""

    def test_known_error_series(self):
        """Statistics after convergence match values computed here from the error series."""
        t = times()
        ex, ey, eth = converging_errors(t)
        s = self.summary_of(make_run(t, ex, ey, eth))
        self.assertTrue(s["converged"])
        self.assertAlmostEqual(s["converge_s"], 2.0, places=9)  # not 0.5: that spell is short
        after = t >= 2.0
        exy = [math.hypot(a, b) for a, b in zip(ex[after], ey[after])]
        yaw = [abs(v) for v in eth[after]]
        gth = circle_gt(t)[2][after]
        cross = [abs(-math.sin(h) * a + math.cos(h) * b)
                 for h, a, b in zip(gth, ex[after], ey[after])]
        self.assertAlmostEqual(s["rmse_xy_m"], math.sqrt(sum(e * e for e in exy) / len(exy)),
                               delta=TOL_M)
        self.assertAlmostEqual(s["p95_xy_m"], percentile_linear(exy, 95), delta=TOL_M)
        self.assertAlmostEqual(s["max_xy_m"], max(exy), delta=TOL_M)
        self.assertAlmostEqual(s["mean_abs_yaw_rad"], sum(yaw) / len(yaw), delta=TOL_RAD)
        self.assertAlmostEqual(s["p95_abs_yaw_rad"], percentile_linear(yaw, 95), delta=TOL_RAD)
        self.assertAlmostEqual(s["mean_abs_cross_track_m"], sum(cross) / len(cross),
                               delta=TOL_M)
        self.assertLess(s["max_xy_m"], 0.1)  # the 0.5 m errors before 2 s are excluded
        self.assertEqual(s["updates"], 101)
        self.assertAlmostEqual(s["duration_s"], 10.0)
        self.assertAlmostEqual(s["update_rate_hz"], 10.1)
        self.assertAlmostEqual(s["ess_fraction_mean"],
                               float(np.mean((500 + 100 * np.sin(t)) / 1000)), delta=TOL_M)
        ums = list(2.0 + 0.1 * np.cos(t))
        self.assertAlmostEqual(s["update_ms_p50"], percentile_linear(ums, 50), delta=TOL_M)
        self.assertAlmostEqual(s["update_ms_p99"], percentile_linear(ums, 99), delta=TOL_M)
        self.assertIsNone(s["odom_only_final_xy_m"])

    def test_never_converges(self):
        """Constant 0.5 m errors: converge_s null, converged false, stats over all rows."""
        t = times()
        s = self.summary_of(make_run(t, np.full(101, 0.3), np.full(101, 0.4),
                                     np.full(101, 0.01)))
        self.assertIsNone(s["converge_s"])
        self.assertFalse(s["converged"])
        self.assertAlmostEqual(s["rmse_xy_m"], 0.5, delta=TOL_M)
        self.assertAlmostEqual(s["max_xy_m"], 0.5, delta=TOL_M)
        self.assertAlmostEqual(s["mean_abs_yaw_rad"], 0.01, delta=TOL_RAD)

    def test_heading_alone_prevents_convergence(self):
        """Small position errors but a heading error above the threshold: not converged."""
        t = times()
        s = self.summary_of(make_run(t, np.full(101, 0.01), np.zeros(101), np.full(101, 0.06)))
        self.assertFalse(s["converged"])

    def test_hold_needs_data_after(self):
        """Good from exactly 1 s before the end converges there; from 0.9 s before, never."""
        t = times()
        for start, expected in ((9.0, 9.0), (9.1, None)):
            good = t >= start - 1e-12
            ex = np.where(good, 0.01, 0.5)
            s = self.summary_of(make_run(t, ex, np.zeros(101), np.zeros(101)))
            self.assertEqual(s["converge_s"], expected, f"good from {start}")

    def test_nan_error_row_breaks_hold(self):
        """A NaN error row inside the window counts as not converged, and is skipped in stats."""
        t = times()
        ex = np.where(t < 2.0, 0.5, 0.02)
        ex[25] = np.nan  # t = 2.5
        s = self.summary_of(make_run(t, ex, np.zeros(101), np.zeros(101)))
        self.assertAlmostEqual(s["converge_s"], 2.6, places=9)
        self.assertAlmostEqual(s["rmse_xy_m"], 0.02, delta=TOL_M)

    def test_nan_ess_and_update_ms(self):
        """All-NaN ess and update_ms give null fields; the error statistics are unaffected."""
        t = times()
        nan = np.full(101, np.nan)
        cols = make_run(t, *converging_errors(t), ess=nan, update_ms=nan)
        s = self.summary_of(cols)
        self.assertIsNone(s["ess_fraction_mean"])
        self.assertIsNone(s["update_ms_p50"])
        self.assertIsNone(s["update_ms_p99"])
        self.assertAlmostEqual(s["converge_s"], 2.0, places=9)
        self.assertIsNotNone(s["rmse_xy_m"])
        self.assertEqual(s["updates"], 101)

    def test_header_only(self):
        """A header-only CSV: updates 0, statistics null, all outputs still written."""
        path = self.csv("empty", None)
        s = mcl_report.summarize(mcl_report.load_run(path), 0.1, 0.05, 1.0)
        self.assertEqual(s["updates"], 0)
        for key in ("rmse_xy_m", "p95_xy_m", "max_xy_m", "mean_abs_yaw_rad", "converge_s",
                    "duration_s", "update_rate_hz", "update_ms_p50", "ess_fraction_mean",
                    "odom_only_final_xy_m"):
            self.assertIsNone(s[key], key)
        self.assertFalse(s["converged"])
        out = os.path.join(self.tmp, "out")
        self.assertEqual(run_main(["--run", f"empty={path}", "--out", out]), 0)
        for png in ("trajectory.png", "errors.png", "ess.png"):
            self.assertGreater(os.path.getsize(os.path.join(out, png)), 0)
        with open(os.path.join(out, "empty_gt.tum")) as f:
            self.assertEqual(f.read(), "")


class OdometryTest(ReportTestCase):
    """Alignment of the odometry-only trajectory."""

    def test_final_drift_is_the_added_drift(self):
        """odom_only_final_xy_m equals the drift added in the odom frame (0.3, -0.4) -> 0.5."""
        s = self.summary_of(odom_run((0.3, -0.4)))
        self.assertAlmostEqual(s["odom_only_final_xy_m"], 0.5, delta=TOL_M)

    def test_zero_drift_lines_up_with_ground_truth(self):
        """Without drift the aligned odometry coincides with ground truth at every row."""
        cols = odom_run((0.0, 0.0))
        s = self.summary_of(cols)
        self.assertLess(s["odom_only_final_xy_m"], 1e-4)
        data = mcl_report.load_run(self.csv("zero", cols))
        (x, y, th), valid = mcl_report.odom_in_map(data)
        self.assertEqual(int(np.argmax(valid)), 3)
        np.testing.assert_allclose(x[3:], cols["gt_x"][3:], atol=1e-9)
        np.testing.assert_allclose(y[3:], cols["gt_y"][3:], atol=1e-9)
        np.testing.assert_allclose(wrap(th[3:] - cols["gt_theta"][3:]), 0.0, atol=1e-9)


class TumTest(ReportTestCase):
    """TUM trajectory export."""

    def read_tum(self, path):
        """Reads a TUM file into a list of lists of fields."""
        with open(path) as f:
            return [line.rstrip("\n").split(" ") for line in f]

    def test_tum_files(self):
        """Line counts, 8 fields, 6-decimal stamps, z = 0, unit quaternions, recovered yaw."""
        cols = odom_run((0.3, -0.4))
        cols["gt_x"] = cols["gt_x"].copy()
        cols["gt_x"][50] = np.nan  # skipped in gt, and ruins err at that row
        path = self.csv("tum", cols)
        out = os.path.join(self.tmp, "out")
        self.assertEqual(run_main(["--run", f"r1={path}", "--out", out]), 0)
        gt = self.read_tum(os.path.join(out, "r1_gt.tum"))
        est = self.read_tum(os.path.join(out, "r1_est.tum"))
        odom = self.read_tum(os.path.join(out, "r1_odom.tum"))
        self.assertEqual(len(gt), 100)
        self.assertEqual(len(est), 101)
        self.assertEqual(len(odom), 98)  # rows 0..2 have no odometry
        expected_yaw = [v for i, v in enumerate(cols["gt_theta"]) if i != 50]
        for fields, yaw in zip(gt, expected_yaw):
            self.assertEqual(len(fields), 8)
            self.assertRegex(fields[0], r"^\d+\.\d{6}$")
            x, y, z, qx, qy, qz, qw = map(float, fields[1:])
            self.assertEqual((z, qx, qy), (0.0, 0.0, 0.0))
            self.assertAlmostEqual(qz * qz + qw * qw, 1.0, places=7)
            self.assertAlmostEqual(float(wrap(2 * math.atan2(qz, qw) - yaw)), 0.0, places=6)
        self.assertAlmostEqual(float(gt[0][0]), STAMP0, places=6)
        for fields in est + odom:
            self.assertEqual(len(fields), 8)


class PgmTest(ReportTestCase):
    """The PGM reader and the map extent."""

    def test_pgm_with_comments(self):
        """Header comments are skipped, rows come top first, the extent uses the origin."""
        pixels = np.array([[0, 100, 254], [205, 254, 0]], dtype=np.uint8)
        with open(os.path.join(self.tmp, "m.pgm"), "wb") as f:
            f.write(b"P5\n# made by a test\n3 2\n# another\n255\n" + pixels.tobytes())
        with open(os.path.join(self.tmp, "m.yaml"), "w") as f:
            f.write("image: m.pgm\nresolution: 0.5\norigin: [-1.0, 2.0, 0.0]\nnegate: 0\n"
                    "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
        img, extent = mcl_report.load_map(os.path.join(self.tmp, "m.yaml"))
        np.testing.assert_allclose(img, pixels / 255.0)
        self.assertEqual(extent, (-1.0, 0.5, 2.0, 3.0))


class CommandLineTest(ReportTestCase):
    """The script as a subprocess."""

    def run_script(self, *args):
        """Runs the script from the temporary directory; returns the CompletedProcess."""
        return subprocess.run([sys.executable, SCRIPT] + list(args), cwd=self.tmp,
                              capture_output=True, text=True, timeout=60)

    def write_map(self):
        """Writes a 12 m x 12 m PGM map (walls at the border) and returns its yaml path."""
        img = np.full((240, 240), 254, dtype=np.uint8)
        img[:4, :], img[-4:, :], img[:, :4], img[:, -4:] = 0, 0, 0, 0
        with open(os.path.join(self.tmp, "room.pgm"), "wb") as f:
            f.write(b"P5\n# test room\n240 240\n255\n" + img.tobytes())
        path = os.path.join(self.tmp, "room.yaml")
        with open(path, "w") as f:
            f.write("image: room.pgm\nresolution: 0.05\norigin: [-2.0, -2.0, 0.0]\n"
                    "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
        return path

    def test_multi_run(self):
        """Three runs: exit 0, summary keys in order, PNGs and TUM files, a table on stdout."""
        t = times()
        names = ["zeta", "alpha", "mid"]
        csvs = [self.csv("a", make_run(t, *converging_errors(t))),
                self.csv("b", odom_run((0.3, -0.4))),
                self.csv("c", make_run(t, np.full(101, 0.5), np.zeros(101), np.zeros(101)))]
        out = os.path.join(self.tmp, "new", "dir")
        args = []
        for name, path in zip(names, csvs):
            args += ["--run", f"{name}={path}"]
        proc = self.run_script(*args, "--out", out, "--map", self.write_map(),
                               "--title", "test runs")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        with open(os.path.join(out, "summary.json")) as f:
            summary = json.load(f)
        self.assertEqual(list(summary), names)
        self.assertIsNone(summary["mid"]["converge_s"])
        self.assertAlmostEqual(summary["alpha"]["odom_only_final_xy_m"], 0.5, delta=TOL_M)
        for png in ("trajectory.png", "errors.png", "ess.png"):
            path = os.path.join(out, png)
            self.assertGreater(os.path.getsize(path), 1000, png)
            with open(path, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        self.assertTrue(os.path.exists(os.path.join(out, "alpha_odom.tum")))
        self.assertFalse(os.path.exists(os.path.join(out, "zeta_odom.tum")))
        lines = proc.stdout.splitlines()
        header = next(line for line in lines if line.startswith("condition"))
        self.assertIn("RMSE [m]", header)
        self.assertIn("update p50 [ms]", header)
        rows = [line.split() for line in lines if line.split() and line.split()[0] in names]
        self.assertEqual([r[0] for r in rows], names)
        self.assertEqual(rows[2][5], "-")  # "mid" never converges
        self.assertTrue(re.match(r"^\d+\.\d+$", rows[0][1]))

    def test_bad_run_argument(self):
        """A --run without '=' exits 2 with a message."""
        proc = self.run_script("--run", "no_equals_sign.csv", "--out", "out")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("NAME=PATH", proc.stderr)

    def test_missing_columns_and_missing_file(self):
        """A CSV without required columns, or a missing CSV, exits 2 naming the problem."""
        cols = make_run(times(), *converging_errors(times()))
        partial = self.csv("partial", cols, [c for c in COLUMNS if c != "err_theta"])
        proc = self.run_script("--run", f"p={partial}", "--out", "out")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("err_theta", proc.stderr)
        missing = os.path.join(self.tmp, "nope.csv")
        self.assertEqual(run_main(["--run", f"x={missing}", "--out", "out"]), 2)


if __name__ == "__main__":
    unittest.main()
