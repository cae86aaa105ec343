"""The racing table of `make bench-racing`: racing_bench's JSON lines, one row per track, speed
cap, slip condition and deskew mode, over the seeds.

usage: racing_table.py FILE [FILE ...] [--markdown]

Each FILE holds racing_bench's JSON lines (`--out`); other lines are skipped. Columns: seeds,
RMSE [m] (mean over the seeds, then the lowest and highest), cross-track p95 [m] (the highest
seed's), max [m] (the highest), mean |heading error| [deg] (mean over the seeds), scans farther
than 1 m from the truth (summed), and for deskew on the change of the mean RMSE against deskew
off in the same runs. Runs with no scan scored show "-", never a figure. Then issue #16's
targets at 8 m/s with moderate slip and deskew on, per track: met or missed by how much.
Exit code 0; 1 when a file cannot be read or holds no racing_bench line; 2 on a bad command line.
"""

import argparse
import json
import math
import sys
from collections import OrderedDict

# Issue #16 (8 m/s, moderate slip, deskew on): (key, limit, text).
TARGETS = [("rmse", 0.05, "RMSE <= 0.05 m"), ("xtrk", 0.05, "cross-track p95 <= 0.05 m"),
           ("max", 0.30, "max <= 0.30 m"), ("yaw", 1.0, "mean |heading error| <= 1 deg")]


def finite(value):
    return isinstance(value, (int, float)) and math.isfinite(value)


def read_records(paths):
    """racing_bench's records from the files, in order; raises OSError or ValueError."""
    records = []
    for path in paths:
        with open(path) as f:
            for line in f:
                line = line.strip()
                if not line.startswith("{"):
                    continue
                record = json.loads(line)
                if record.get("tool") == "racing_bench":
                    records.append(record)
    if not records:
        raise ValueError("no racing_bench line in " + ", ".join(paths))
    return records


def aggregate(records):
    """OrderedDict (track, speed, slip, deskew) -> the row's figures over its seeds."""
    groups = OrderedDict()
    for r in records:
        track = r["map"].rsplit("/", 1)[-1].split(".")[0]
        groups.setdefault((track, r["speed_cap"], r["slip"], r["deskew"]), []).append(r)
    rows = OrderedDict()
    for key, runs in groups.items():
        scored = [r for r in runs if r.get("scans", 0) > 0 and finite(r.get("rmse_m"))]
        row = {"seeds": len(runs), "scored": len(scored),
               "lost": sum(int(r.get("scans_beyond_1m", 0)) for r in scored)}
        if scored:
            rmse = [r["rmse_m"] for r in scored]
            row.update(rmse=sum(rmse) / len(rmse), rmse_lo=min(rmse), rmse_hi=max(rmse),
                       xtrk=max(r["cross_track_p95_m"] for r in scored),
                       max=max(r["max_m"] for r in scored),
                       yaw=sum(r["mean_abs_yaw_deg"] for r in scored) / len(scored))
        rows[key] = row
    for (track, speed, slip, deskew), row in rows.items():
        off = rows.get((track, speed, slip, "off"))
        if deskew == "on" and off and "rmse" in row and off.get("rmse"):
            row["change"] = (row["rmse"] - off["rmse"]) / off["rmse"]
    return rows


def fmt(row, key, spec):
    return format(row[key], spec) if key in row else "-"


def table(rows, markdown):
    head = ["track", "speed cap", "slip", "deskew", "seeds", "RMSE [m]", "cross-track p95 [m]",
            "max [m]", "mean |heading| [deg]", "scans > 1 m", "RMSE vs deskew off"]
    body = []
    for (track, speed, slip, deskew), r in rows.items():
        rmse = "-" if "rmse" not in r else "%.3f (%.3f-%.3f)" % (r["rmse"], r["rmse_lo"],
                                                               r["rmse_hi"])
        change = "%+.0f %%" % (100 * r["change"]) if "change" in r else ""
        seeds = str(r["seeds"]) if r["scored"] == r["seeds"] else "%d of %d" % (r["scored"],
                                                                                 r["seeds"])
        cells = [track, "%g" % speed, slip, deskew, seeds, rmse, fmt(r, "xtrk", ".3f"),
                 fmt(r, "max", ".3f"), fmt(r, "yaw", ".2f"), str(r["lost"]), change]
        body.append(cells)
    if markdown:
        return (["| " + " | ".join(h.replace("|", "\\|") for h in head) + " |",
                 "|" + "---|" * len(head)] + ["| " + " | ".join(c) + " |" for c in body])
    widths = [max(len(row[i]) for row in [head] + body) for i in range(len(head))]
    return ["  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in [head] + body]


def verdicts(rows):
    lines = []
    for (track, speed, slip, deskew), r in rows.items():
        if speed != 8 or slip != "moderate" or deskew != "on" or "rmse" not in r:
            continue
        for key, limit, text in TARGETS:
            value = r[key]
            state = "met" if value <= limit else "missed by %.3g" % (value - limit)
            lines.append("%s, 8 m/s, moderate slip: %s: %.3f, %s" % (track, text, value, state))
        if "change" in r:
            state = "met" if r["change"] <= -0.25 else "missed"
            lines.append("%s, 8 m/s, moderate slip: RMSE at least 25 %% lower with deskew: "
                         "%+.0f %%, %s" % (track, 100 * r["change"], state))
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="The racing table of racing_bench's JSON lines, over the seeds.")
    parser.add_argument("files", nargs="+", help="racing_bench --out files")
    parser.add_argument("--markdown", action="store_true", help="a markdown table")
    args = parser.parse_args(argv)
    try:
        rows = aggregate(read_records(args.files))
    except (OSError, ValueError, KeyError) as e:
        print("racing_table: %s" % e, file=sys.stderr)
        return 1
    print("\n".join(table(rows, args.markdown) + [""] + verdicts(rows)))
    return 0
