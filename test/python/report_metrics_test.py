#!/usr/bin/env python3
"""Tests of racecar_mcl.report.metrics (mcl_report's statistics) on synthetic runs.

Run from anywhere: python3 test/python/report_metrics_test.py
"""

import math
import os
import unittest

import numpy as np

from report_fixtures import (TOL_M, TOL_RAD, ReportTestCase, circle_gt, converging_errors,
                             make_run, odom_run, percentile_linear, run_main, times, wrap)

from racecar_mcl.report import metrics
from racecar_mcl.report import io as report_io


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
        self.assertAlmostEqual(s["p95_abs_cross_track_m"], percentile_linear(cross, 95),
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
        s = metrics.summarize(report_io.load_run(path), 0.1, 0.05, 1.0)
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
        data = report_io.load_run(self.csv("zero", cols))
        (x, y, th), valid = metrics.odom_in_map(data)
        self.assertEqual(int(np.argmax(valid)), 3)
        np.testing.assert_allclose(x[3:], cols["gt_x"][3:], atol=1e-9)
        np.testing.assert_allclose(y[3:], cols["gt_y"][3:], atol=1e-9)
        np.testing.assert_allclose(wrap(th[3:] - cols["gt_theta"][3:]), 0.0, atol=1e-9)



if __name__ == "__main__":
    unittest.main()
