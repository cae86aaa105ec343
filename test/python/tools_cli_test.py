#!/usr/bin/env python3
"""Every script in scripts/ answers --help (exit 0) and refuses bad arguments with exit 2 and a
message; plot_map.py and
plot_raycast_bench.py draw their figures (python3 unittest).

Run from anywhere: python3 test/python/tools_cli_test.py
"""

import glob
import importlib.util
import json
import os
import subprocess
import sys
import unittest

from testutil import ROOT, SCRIPTS, TempDirTest, run_main

TOOLS = sorted(p for p in glob.glob(os.path.join(SCRIPTS, "*.py"))
               if not os.path.basename(p).startswith("_"))


def load_tools():
    """Imports every script of TOOLS as a module (its main is not run).

    Returns:
        A list of (module, file name).
    """
    if SCRIPTS not in sys.path:
        sys.path.insert(0, SCRIPTS)  # where a script finds _source_tree
    out = []
    for script in TOOLS:
        name = os.path.basename(script)
        spec = importlib.util.spec_from_file_location(name[:-3], script)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        out.append((module, name))
    return out


def run(script, *args, cwd=None):
    """Runs a script with python3; returns the CompletedProcess."""
    return subprocess.run([sys.executable, script] + list(args), capture_output=True, text=True,
                          timeout=120, cwd=cwd)


class ToolsCliTest(TempDirTest):
    """The command-line contract of the tools."""

    def test_help(self):
        """--help: usage, exit 0, for every tool (in-process through the script's own import of
        its main) and, as `python3 scripts/NAME.py --help` from outside the checkout, for one
        tool of each kind (importer, report, map generator)."""
        self.assertEqual(len(TOOLS), 12)  # the twelve Python tools of scripts/
        for module, name in load_tools():
            code, out = run_main(module.main, ["--help"])
            self.assertEqual(code, 0, name)
            self.assertIn("usage:", out, name)
        for name in ("carmen_to_bag.py", "mcl_report.py", "make_maps.py"):
            proc = run(os.path.join(SCRIPTS, name), "--help", cwd=self.tmp)
            self.assertEqual(proc.returncode, 0, f"{name}: {proc.stderr}")
            self.assertIn("usage:", proc.stdout, name)

    def test_bad_arguments(self):
        """An unknown flag: exit 2 with argparse's message, for every tool (in-process through
        the script's own import of its main; one as a subprocess)."""
        for module, name in load_tools():
            code, out = run_main(module.main, ["--no-such-flag"])
            self.assertEqual(code, 2, name)
            self.assertIn("error:", out, name)
        proc = run(os.path.join(SCRIPTS, "cmu_map.py"), "only-one-argument")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("error", proc.stderr)
        self.assertNotIn("Traceback", proc.stderr)

    def test_plot_map(self):
        script = os.path.join(SCRIPTS, "plot_map.py")
        out = self.path("small.png")
        proc = run(script, os.path.join(ROOT, "maps", "small.yaml"), out)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        with open(out, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        proc = run(script, self.path("missing.yaml"), out)
        self.assertEqual(proc.returncode, 2)
        self.assertIn("missing.yaml", proc.stderr)

    def test_plot_raycast_bench(self):
        script = os.path.join(SCRIPTS, "plot_raycast_bench.py")
        rows = [{"queries": q, "method": m, "threads": 1, "ns_per_ray": 100.0}
                for q in ("random", "grid") for m in ("cddt", "lut")]
        src = self.write("r.jsonl", "table\n" + "".join(json.dumps(r) + "\n" for r in rows))
        base = self.write("b.jsonl", "".join(json.dumps(dict(r, ns_per_ray=150.0)) + "\n"
                                             for r in rows))
        out = self.path("r.png")
        proc = run(script, src, out)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertGreater(os.path.getsize(out), 1000)
        proc = run(script, base, src, out, "--labels", "before,after")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        proc = run(script, base, src, out, "--labels", "one")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("1 labels for 2", proc.stderr)
        proc = run(script, self.write("bad.jsonl", '{"queries": "grid"}\n'), out)
        self.assertEqual(proc.returncode, 2)
        self.assertIn("bad.jsonl:1", proc.stderr)
        proc = run(script, self.write("empty.jsonl", "no results\n"), out)
        self.assertEqual(proc.returncode, 2)
        self.assertIn("no one-thread result", proc.stderr)

    def test_raycast_plot_takes_the_median_of_rounds(self):
        from racecar_mcl import raycast_plot
        rows = [{"queries": "grid", "method": "cddt", "threads": 1, "ns_per_ray": v}
                for v in (90.0, 50.0, 70.0)]
        src = self.write("rounds.jsonl", "".join(json.dumps(r) + "\n" for r in rows))
        self.assertEqual(raycast_plot.read_results(src), {("grid", "cddt"): 70.0})


if __name__ == "__main__":
    unittest.main()
