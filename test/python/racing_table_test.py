#!/usr/bin/env python3
"""Tests of racecar_mcl.racing_table (scripts/racing_table.py): rows over the seeds, the deskew
change, runs without scored scans, the targets' verdicts, refused input (python3 unittest).

Run from anywhere: python3 test/python/racing_table_test.py
"""

import json
import os
import unittest

from testutil import TempDirTest, run_main

from racecar_mcl import racing_table


def record(seed, deskew, rmse, speed=8.0, slip="moderate", scans=100, **more):
    r = {"tool": "racing_bench", "map": "/x/maps/switchback.yaml", "speed_cap": speed,
         "slip": slip, "seed": seed, "deskew": deskew, "rmse_m": rmse, "cross_track_p95_m": 0.01,
         "max_m": 0.2, "mean_abs_yaw_deg": 0.3, "scans_beyond_1m": 0, "scans": scans}
    r.update(more)
    return r


class RacingTableTest(TempDirTest):
    """The table of make bench-racing."""

    def write(self, records, name="racing.jsonl"):
        path = os.path.join(self.tmp, name)
        with open(path, "w") as f:
            f.write(" speed slip ... (racing_bench's table line)\n")
            for r in records:
                f.write(json.dumps(r) + "\n")
        return path

    def test_rows_over_seeds_and_the_deskew_change(self):
        path = self.write([record(1, "on", 0.04), record(1, "off", 0.08, max_m=0.6),
                           record(2, "on", 0.06, cross_track_p95_m=0.07, scans_beyond_1m=2),
                           record(2, "off", 0.08)])
        code, text = run_main(racing_table.main, [path, "--markdown"])
        self.assertEqual(code, 0, text)
        lines = text.splitlines()
        # mean RMSE (0.05) with its range, the highest cross-track p95 and max, summed scans.
        self.assertEqual(lines[2], "| switchback | 8 | moderate | on | 2 | 0.050 (0.040-0.060) "
                         "| 0.070 | 0.200 | 0.30 | 2 | -38 % |")
        self.assertEqual(lines[3], "| switchback | 8 | moderate | off | 2 | 0.080 (0.080-0.080) "
                         "| 0.010 | 0.600 | 0.30 | 0 |  |")
        self.assertIn("RMSE <= 0.05 m: 0.050, met", text)
        self.assertIn("cross-track p95 <= 0.05 m: 0.070, missed by 0.02", text)
        self.assertIn("RMSE at least 25 % lower with deskew: -38 %, met", text)

    def test_a_run_without_scans_shows_no_figure(self):
        path = self.write([record(1, "on", float("nan"), speed=2.0, scans=0),
                           record(1, "off", 0.03, speed=2.0)])
        code, text = run_main(racing_table.main, [path])
        self.assertEqual(code, 0, text)
        on = text.splitlines()[1].split()
        self.assertEqual(on[:5], ["switchback", "2", "moderate", "on", "0"])
        self.assertEqual(on[5:9], ["of", "1", "-", "-"])
        self.assertNotIn("nan", text)
        self.assertNotIn("met", text)  # no 8 m/s row: no verdict

    def test_refuses_files_without_racing_lines(self):
        empty = self.write([], "empty.jsonl")
        code, text = run_main(racing_table.main, [empty])
        self.assertEqual(code, 1)
        self.assertIn("no racing_bench line", text)
        code, text = run_main(racing_table.main, [os.path.join(self.tmp, "absent.jsonl")])
        self.assertEqual(code, 1)
        self.assertEqual(run_main(racing_table.main, [])[0], 2)


if __name__ == "__main__":
    unittest.main()
