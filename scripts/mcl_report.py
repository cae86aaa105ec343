#!/usr/bin/env python3
"""Summarises localizer evaluation runs: error statistics, plots and TUM files for evo.

Each run is one evaluator CSV (one row per localizer update) with the columns

    t,stamp,gt_x,gt_y,gt_theta,est_x,est_y,est_theta,odom_x,odom_y,odom_theta,
    err_x,err_y,err_theta,err_xy,along_track,cross_track,ess,particles,update_ms

(extra columns are ignored). Any value may be `nan`; a header-only file is a run with no data.

Usage:
    mcl_report.py --run NAME=PATH.csv [--run NAME2=PATH2.csv ...] --out DIR
                  [--map MAP.yaml] [--converge-xy 0.10] [--converge-yaw 0.05]
                  [--converge-hold 1.0] [--title TEXT]

Outputs in DIR: summary.json, trajectory.png, errors.png, ess.png and, per run,
NAME_gt.tum, NAME_est.tum and (if the run has odometry) NAME_odom.tum. A table of the main
figures is printed to stdout. Exit code 0 on success, 2 on bad input (unreadable CSV, missing
columns, malformed --run, unreadable map).

Definitions:
    A row is "good" when err_xy < converge_xy and |err_theta| < converge_yaw; a row with a
    NaN in err_xy or err_theta is not good.

    converge_s: the smallest t of a row i such that (a) the last row's t >= t_i + hold and
    (b) every row with t in [t_i, t_i + hold] is good. null (and converged false) if no row
    qualifies. A tolerance of 1e-9 s is applied to both comparisons against t_i + hold, so
    that sample times such as 0.1 * k are not lost to rounding.

    "After convergence" means the rows with t >= converge_s; for a run that never converges
    it means all rows. Each statistic skips the rows where its own input is NaN:
        rmse_xy_m              sqrt(mean(err_xy^2))
        p95_xy_m               numpy.percentile(err_xy, 95), linear interpolation
        max_xy_m               max(err_xy)
        mean_abs_yaw_rad       mean(|err_theta|)
        p95_abs_yaw_rad        numpy.percentile(|err_theta|, 95)
        mean_abs_cross_track_m mean(|cross_track|)
    Whole-run figures:
        updates                number of rows
        duration_s             last t - first t (null with no rows)
        update_rate_hz         updates / duration_s (null if the duration is 0 or null)
        update_ms_p50/_p99     percentiles of the finite update_ms values (null if none)
        ess_fraction_mean      mean of ess / particles over rows where both are finite and
                               particles > 0 (null if none)
        odom_only_final_xy_m   see below (null without odometry)
    Metres, seconds, Hz and ms are rounded to 4 decimals, radians to 5.

    Odometry only: the first row with finite odom and ground-truth poses fixes the odom frame
    in the map frame, T_map_odom = gt(row0) * inverse(odom(row0)) (SE(2)); every odometry pose
    is then shown as T_map_odom * odom(row). odom_only_final_xy_m is the position distance
    between that pose and the ground truth at the last row where both are finite: how far
    dead reckoning alone would have drifted.
"""

import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

COLUMNS = ("t,stamp,gt_x,gt_y,gt_theta,est_x,est_y,est_theta,odom_x,odom_y,odom_theta,"
           "err_x,err_y,err_theta,err_xy,along_track,cross_track,ess,particles,update_ms"
           ).split(",")
TIME_EPS = 1e-9  # seconds, tolerance of the convergence window bounds
ZOOM_MARGIN_M = 2.0
DPI = 120
MAX_COLUMNS_PER_FIGURE = 5


class ReportError(Exception):
    """A user-facing input error; main() prints it and exits with code 2."""


# ----------------------------------------------------------------------------------------------
# Input


def parse_run_arg(text):
    """Splits a --run argument 'NAME=PATH' into (name, path).

    Args:
        text: the argument as given on the command line.

    Returns:
        A (name, path) tuple of non-empty strings.

    Raises:
        ReportError: if there is no '=', either side is empty or NAME is not a file name.
    """
    name, sep, path = text.partition("=")
    if not sep or not name or not path:
        raise ReportError(f"bad --run '{text}': expected NAME=PATH.csv")
    if "/" in name or os.sep in name or name in (".", ".."):
        raise ReportError(f"bad --run '{text}': NAME is used in file names, no '/' allowed")
    return name, path


def parse_float(text):
    """Parses one CSV cell; an empty cell is NaN.

    Args:
        text: the cell text.

    Returns:
        The value as a float.

    Raises:
        ValueError: if the text is not a number.
    """
    text = text.strip()
    return float(text) if text else math.nan


def read_rows(path):
    """Reads a CSV file into its header and data rows.

    Args:
        path: the CSV file.

    Returns:
        (header, rows): a list of column names and a list of lists of cell strings.

    Raises:
        ReportError: if the file cannot be read.
    """
    try:
        with open(path, newline="") as f:
            lines = [row for row in csv.reader(f) if row]
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise ReportError(f"cannot read CSV '{path}': {e}") from e
    if not lines:
        return [], []
    return [c.strip() for c in lines[0]], lines[1:]


def load_run(path):
    """Loads an evaluator CSV into a dict of float arrays, one per required column.

    Rows with a non-finite t are dropped (with a warning), since they cannot be placed in time.

    Args:
        path: the CSV file.

    Returns:
        A dict mapping each name in COLUMNS to a 1-D numpy float array (all the same length).

    Raises:
        ReportError: if the file is unreadable, a column is missing or a cell is not a number.
    """
    header, rows = read_rows(path)
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise ReportError(f"CSV '{path}' lacks column(s): {', '.join(missing)}")
    index = [header.index(c) for c in COLUMNS]
    values = np.full((len(rows), len(COLUMNS)), np.nan)
    for r, row in enumerate(rows):
        if len(row) != len(header):
            raise ReportError(f"{path}:{r + 2}: {len(row)} fields, header has {len(header)}")
        try:
            values[r] = [parse_float(row[i]) for i in index]
        except ValueError as e:
            raise ReportError(f"{path}:{r + 2}: {e}") from e
    data = {c: values[:, k] for k, c in enumerate(COLUMNS)}
    keep = np.isfinite(data["t"])
    if not keep.all():
        print(f"warning: {path}: dropping {np.count_nonzero(~keep)} row(s) without a finite t",
              file=sys.stderr)
        data = {c: v[keep] for c, v in data.items()}
    return data


# ----------------------------------------------------------------------------------------------
# Geometry


def wrap_angle(a):
    """Wraps angles to (-pi, pi].

    Args:
        a: angle(s) in radians, scalar or array.

    Returns:
        The wrapped angle(s), same shape.
    """
    wrapped = np.mod(np.asarray(a, dtype=float) + math.pi, 2.0 * math.pi) - math.pi
    return np.where(wrapped == -math.pi, math.pi, wrapped)


def se2_compose(a, b):
    """Composes SE(2) poses: a * b (b expressed in a's frame).

    Args:
        a: (x, y, theta) tuple of scalars or arrays.
        b: (x, y, theta) tuple of scalars or arrays.

    Returns:
        The composed (x, y, theta), theta wrapped to (-pi, pi].
    """
    ax, ay, at = a
    bx, by, bt = b
    c, s = np.cos(at), np.sin(at)
    return ax + c * bx - s * by, ay + s * bx + c * by, wrap_angle(at + bt)


def se2_inverse(a):
    """Inverts an SE(2) pose.

    Args:
        a: (x, y, theta) tuple of scalars or arrays.

    Returns:
        The inverse (x, y, theta).
    """
    ax, ay, at = a
    c, s = np.cos(at), np.sin(at)
    return -c * ax - s * ay, s * ax - c * ay, wrap_angle(-at)


def pose_arrays(data, prefix):
    """Returns the (x, y, theta) arrays of one pose group of a run.

    Args:
        data: a run as returned by load_run.
        prefix: 'gt', 'est' or 'odom'.

    Returns:
        A tuple of three numpy arrays.
    """
    return data[prefix + "_x"], data[prefix + "_y"], data[prefix + "_theta"]


def finite_rows(pose):
    """Marks the rows where all three components of a pose are finite.

    Args:
        pose: (x, y, theta) arrays.

    Returns:
        A boolean numpy array.
    """
    return np.isfinite(pose[0]) & np.isfinite(pose[1]) & np.isfinite(pose[2])


def odom_in_map(data):
    """Puts the odometry poses into the map frame, aligned with ground truth at the first row.

    Args:
        data: a run as returned by load_run.

    Returns:
        (pose, valid): pose is an (x, y, theta) tuple of arrays in the map frame (NaN where the
        odometry is not finite) and valid marks the rows where both it and ground truth are
        finite; or None if no row has finite odometry and ground truth.
    """
    odom, gt = pose_arrays(data, "odom"), pose_arrays(data, "gt")
    valid = finite_rows(odom) & finite_rows(gt)
    if not valid.any():
        return None
    i = int(np.argmax(valid))
    odom0 = tuple(p[i] for p in odom)
    map_odom = se2_compose(tuple(p[i] for p in gt), se2_inverse(odom0))
    return se2_compose(map_odom, odom), valid


def odom_final_drift(data, aligned):
    """Position distance between aligned odometry and ground truth at the last valid row.

    Args:
        data: a run as returned by load_run.
        aligned: the result of odom_in_map(data), or None.

    Returns:
        The distance in metres, or None without odometry.
    """
    if aligned is None:
        return None
    pose, valid = aligned
    i = int(np.flatnonzero(valid)[-1])
    return math.hypot(pose[0][i] - data["gt_x"][i], pose[1][i] - data["gt_y"][i])


# ----------------------------------------------------------------------------------------------
# Statistics


def converge_time(t, err_xy, err_theta, xy_tol, yaw_tol, hold):
    """Finds the convergence time (see the module docstring).

    Args:
        t: row times, increasing.
        err_xy: position error per row [m].
        err_theta: heading error per row [rad].
        xy_tol: position threshold [m].
        yaw_tol: heading threshold [rad].
        hold: how long both must hold [s].

    Returns:
        The t of the first qualifying row, or None.
    """
    if len(t) == 0:
        return None
    with np.errstate(invalid="ignore"):
        good = (err_xy < xy_tol) & (np.abs(err_theta) < yaw_tol)
    bad_before = np.concatenate([[0], np.cumsum(~good)])
    window_end = np.searchsorted(t, t + hold + TIME_EPS, side="right")
    clean = bad_before[window_end] - bad_before[np.arange(len(t))] == 0
    held = t[-1] >= t + hold - TIME_EPS
    hits = np.flatnonzero(clean & held)
    return float(t[hits[0]]) if hits.size else None


def finite(values):
    """Drops the non-finite entries of an array.

    Args:
        values: a numpy array.

    Returns:
        The finite entries.
    """
    return values[np.isfinite(values)]


def rounded(value, digits):
    """Rounds a statistic for the summary; None stays None.

    Args:
        value: a number or None.
        digits: decimals to keep.

    Returns:
        A float rounded to digits, or None.
    """
    return None if value is None else round(float(value), digits)


def stat(values, func, digits):
    """Applies a statistic to the finite values of an array.

    Args:
        values: a numpy array (may contain NaN).
        func: a function of a non-empty 1-D array.
        digits: decimals to round the result to.

    Returns:
        The rounded statistic, or None if there are no finite values.
    """
    values = finite(values)
    return rounded(func(values), digits) if values.size else None


def rmse(values):
    """Root mean square of an array."""
    return math.sqrt(np.mean(np.square(values)))


def p95(values):
    """95th percentile (linear interpolation) of an array."""
    return np.percentile(values, 95)


def p50(values):
    """Median (linear interpolation) of an array."""
    return np.percentile(values, 50)


def p99(values):
    """99th percentile (linear interpolation) of an array."""
    return np.percentile(values, 99)


def error_stats(data, since):
    """Error statistics over the rows with t >= since.

    Args:
        data: a run as returned by load_run.
        since: a time, or None for all rows.

    Returns:
        A dict with rmse_xy_m, p95_xy_m, max_xy_m, mean_abs_yaw_rad, p95_abs_yaw_rad and
        mean_abs_cross_track_m (each None without finite data).
    """
    rows = data["t"] >= since if since is not None else np.ones(len(data["t"]), dtype=bool)
    xy, yaw = data["err_xy"][rows], np.abs(data["err_theta"][rows])
    return {
        "rmse_xy_m": stat(xy, rmse, 4),
        "p95_xy_m": stat(xy, p95, 4),
        "max_xy_m": stat(xy, np.max, 4),
        "mean_abs_yaw_rad": stat(yaw, np.mean, 5),
        "p95_abs_yaw_rad": stat(yaw, p95, 5),
        "mean_abs_cross_track_m": stat(np.abs(data["cross_track"][rows]), np.mean, 4),
    }


def ess_fraction(data):
    """ESS / N per row; NaN where either is missing or N <= 0.

    Args:
        data: a run as returned by load_run.

    Returns:
        A numpy array.
    """
    ess, n = data["ess"], data["particles"]
    ok = np.isfinite(ess) & np.isfinite(n) & (n > 0)
    return np.where(ok, ess / np.where(ok, n, 1.0), np.nan)


def timing_stats(data):
    """Whole-run counts, duration, rate, update time percentiles and mean ESS fraction.

    Args:
        data: a run as returned by load_run.

    Returns:
        A dict with updates, duration_s, update_rate_hz, update_ms_p50, update_ms_p99 and
        ess_fraction_mean.
    """
    t = data["t"]
    updates = len(t)
    duration = float(t[-1] - t[0]) if updates else None
    rate = updates / duration if duration else None
    return {
        "updates": updates,
        "duration_s": rounded(duration, 4),
        "update_rate_hz": rounded(rate, 4),
        "update_ms_p50": stat(data["update_ms"], p50, 4),
        "update_ms_p99": stat(data["update_ms"], p99, 4),
        "ess_fraction_mean": stat(ess_fraction(data), np.mean, 4),
    }


def summarize(data, xy_tol, yaw_tol, hold):
    """Builds the summary dict of one run (see the module docstring).

    Args:
        data: a run as returned by load_run.
        xy_tol: convergence position threshold [m].
        yaw_tol: convergence heading threshold [rad].
        hold: convergence hold time [s].

    Returns:
        A dict of JSON-serialisable values, in a fixed key order.
    """
    conv = converge_time(data["t"], data["err_xy"], data["err_theta"], xy_tol, yaw_tol, hold)
    summary = error_stats(data, conv)
    summary["converge_s"] = rounded(conv, 4)
    summary["converged"] = conv is not None
    summary.update(timing_stats(data))
    summary["odom_only_final_xy_m"] = rounded(odom_final_drift(data, odom_in_map(data)), 4)
    return summary


# ----------------------------------------------------------------------------------------------
# Text outputs


def fmt(value, spec):
    """Formats a table cell; None is '-'.

    Args:
        value: a number or None.
        spec: a format spec such as '.3f'.

    Returns:
        The cell text.
    """
    return "-" if value is None else format(value, spec)


TABLE_HEADS = ["condition", "RMSE [m]", "p95 [m]", "max [m]", "|yaw| [deg]", "converge [s]",
               "updates", "rate [Hz]", "update p50 [ms]"]


def table_row(name, s):
    """Formats one run's table cells.

    Args:
        name: the run name.
        s: the run's summary dict.

    Returns:
        A list of cell strings matching TABLE_HEADS.
    """
    yaw = s["mean_abs_yaw_rad"]
    yaw_deg = None if yaw is None else math.degrees(yaw)
    return [name, fmt(s["rmse_xy_m"], ".3f"), fmt(s["p95_xy_m"], ".3f"),
            fmt(s["max_xy_m"], ".3f"), fmt(yaw_deg, ".2f"), fmt(s["converge_s"], ".2f"),
            str(s["updates"]), fmt(s["update_rate_hz"], ".1f"), fmt(s["update_ms_p50"], ".3f")]


def format_table(summaries):
    """Renders the summaries as a fixed-width text table.

    Args:
        summaries: a dict of run name -> summary dict, in order.

    Returns:
        The table as a string (no trailing newline): the condition column is left-aligned,
        the numbers right-aligned.
    """
    rows = [TABLE_HEADS] + [table_row(name, s) for name, s in summaries.items()]
    widths = [max(len(r[k]) for r in rows) for k in range(len(TABLE_HEADS))]
    lines = ["  ".join(c.ljust(w) if k == 0 else c.rjust(w)
                       for k, (c, w) in enumerate(zip(r, widths))) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def write_summary(summaries, out_dir):
    """Writes summary.json.

    Args:
        summaries: a dict of run name -> summary dict, in order.
        out_dir: the output directory.
    """
    with open(os.path.join(out_dir, "summary.json"), "w") as f:
        json.dump(summaries, f, indent=2)
        f.write("\n")


def tum_lines(stamp, pose):
    """Formats poses as TUM trajectory lines, skipping rows with non-finite values.

    Args:
        stamp: absolute times [s].
        pose: (x, y, theta) arrays in the map frame.

    Returns:
        A list of 'stamp x y z qx qy qz qw' strings.
    """
    x, y, theta = pose
    ok = np.isfinite(stamp) & finite_rows(pose)
    return [f"{s:.6f} {px:.6f} {py:.6f} 0 0 0 {math.sin(th / 2):.9f} {math.cos(th / 2):.9f}"
            for s, px, py, th in zip(stamp[ok], x[ok], y[ok], theta[ok])]


def write_tum(path, stamp, pose):
    """Writes one TUM trajectory file.

    Args:
        path: the file to write.
        stamp: absolute times [s].
        pose: (x, y, theta) arrays in the map frame.
    """
    with open(path, "w") as f:
        f.writelines(line + "\n" for line in tum_lines(stamp, pose))


def write_tum_files(name, data, out_dir):
    """Writes NAME_gt.tum, NAME_est.tum and, with odometry, NAME_odom.tum.

    Args:
        name: the run name.
        data: a run as returned by load_run.
        out_dir: the output directory.
    """
    stamp = data["stamp"]
    write_tum(os.path.join(out_dir, f"{name}_gt.tum"), stamp, pose_arrays(data, "gt"))
    write_tum(os.path.join(out_dir, f"{name}_est.tum"), stamp, pose_arrays(data, "est"))
    aligned = odom_in_map(data)
    if aligned is not None:
        write_tum(os.path.join(out_dir, f"{name}_odom.tum"), stamp, aligned[0])


# ----------------------------------------------------------------------------------------------
# Map


def pgm_header(raw):
    """Parses a binary PGM header, skipping comments.

    Args:
        raw: the file contents as bytes.

    Returns:
        (width, height, maxval, offset): offset is where the pixel data starts.

    Raises:
        ValueError: if the header is not a P5 header.
    """
    tokens, pos = [], 0
    while len(tokens) < 4:
        while pos < len(raw) and raw[pos:pos + 1].isspace():
            pos += 1
        if raw[pos:pos + 1] == b"#":
            pos = raw.find(b"\n", pos)
            pos = len(raw) if pos < 0 else pos
            continue
        start = pos
        while pos < len(raw) and not raw[pos:pos + 1].isspace() and raw[pos:pos + 1] != b"#":
            pos += 1
        if start == pos:
            raise ValueError("truncated PGM header")
        tokens.append(raw[start:pos].decode("ascii"))
    if tokens[0] != "P5":
        raise ValueError(f"not a binary PGM (magic {tokens[0]!r})")
    return int(tokens[1]), int(tokens[2]), int(tokens[3]), pos + 1


def read_pgm(path):
    """Reads a binary (P5) PGM image.

    Args:
        path: the image file.

    Returns:
        A (height, width) float array of gray values scaled to [0, 1], top row first.

    Raises:
        ValueError: if the file is not a readable P5 PGM.
    """
    with open(path, "rb") as f:
        raw = f.read()
    width, height, maxval, offset = pgm_header(raw)
    dtype = np.dtype(">u2") if maxval > 255 else np.uint8
    count = width * height
    pixels = np.frombuffer(raw, dtype=dtype, count=count, offset=offset)
    return pixels.reshape(height, width).astype(float) / maxval


def read_image(path):
    """Reads a PGM or PNG map image as gray values in [0, 1].

    Args:
        path: the image file.

    Returns:
        A (height, width) float array, top row first.
    """
    if path.lower().endswith(".pgm"):
        return read_pgm(path)
    img = np.asarray(mpimg.imread(path), dtype=float)
    if img.max(initial=0.0) > 1.0:
        img = img / 255.0
    if img.ndim == 3:
        img = img[..., :3].mean(axis=2) if img.shape[2] >= 3 else img[..., 0]
    return img


def load_map(yaml_path):
    """Loads a map_server map for display.

    Args:
        yaml_path: the map yaml file.

    Returns:
        (image, extent): a gray image in [0, 1] with free space light and walls dark, and the
        (left, right, bottom, top) world extent for imshow.

    Raises:
        ReportError: if the yaml or the image cannot be read.
    """
    try:
        with open(yaml_path) as f:
            meta = yaml.safe_load(f)
        image_path = os.path.join(os.path.dirname(yaml_path), meta["image"])
        img = read_image(image_path)
        res = float(meta["resolution"])
        ox, oy = float(meta["origin"][0]), float(meta["origin"][1])
        yaw = float(meta["origin"][2]) if len(meta["origin"]) > 2 else 0.0
    except (OSError, ValueError, KeyError, TypeError, IndexError, yaml.YAMLError) as e:
        raise ReportError(f"cannot load map '{yaml_path}': {e}") from e
    if yaw != 0.0:
        print(f"warning: map origin yaw {yaw} ignored in the plots", file=sys.stderr)
    if meta.get("negate", 0):
        img = 1.0 - img
    height, width = img.shape
    return img, (ox, ox + width * res, oy, oy + height * res)


# ----------------------------------------------------------------------------------------------
# Plots


def no_data(ax):
    """Writes a 'no data' note in the middle of an axes.

    Args:
        ax: a matplotlib axes.
    """
    ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center",
            fontsize=12, color="gray")


def run_color(k):
    """The colour of the k-th run in the multi-run plots.

    Args:
        k: the run index.

    Returns:
        A matplotlib colour string.
    """
    return f"C{k % 10}"


def zoom(ax, poses):
    """Zooms an axes to the bounding box of the given poses plus ZOOM_MARGIN_M.

    Args:
        ax: a matplotlib axes.
        poses: a list of (x, y, theta) tuples of arrays.

    Returns:
        True if there was a finite point to zoom to.
    """
    xs = np.concatenate([finite(p[0]) for p in poses])
    ys = np.concatenate([finite(p[1]) for p in poses])
    if not xs.size or not ys.size:
        return False
    ax.set_xlim(xs.min() - ZOOM_MARGIN_M, xs.max() + ZOOM_MARGIN_M)
    ax.set_ylim(ys.min() - ZOOM_MARGIN_M, ys.max() + ZOOM_MARGIN_M)
    return True


def plot_run_trajectory(ax, name, data, the_map):
    """Draws one run's trajectory panel.

    Args:
        ax: a matplotlib axes.
        name: the run name (panel title).
        data: a run as returned by load_run.
        the_map: (image, extent) from load_map, or None.
    """
    if the_map is not None:
        ax.imshow(the_map[0], cmap="gray", vmin=0.0, vmax=1.0, extent=the_map[1],
                  interpolation="nearest", zorder=0)
    gt, est = pose_arrays(data, "gt"), pose_arrays(data, "est")
    ax.plot(gt[0], gt[1], "-", color="k", lw=1.4, label="ground truth")
    ax.plot(est[0], est[1], "--", color="C0", lw=1.2, label="estimate")
    poses = [gt, est]
    aligned = odom_in_map(data)
    if aligned is not None:
        ax.plot(aligned[0][0], aligned[0][1], ":", color="C3", lw=1.4, label="odometry only")
        poses.append(aligned[0])
    if not zoom(ax, poses):
        no_data(ax)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(name)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if len(data["t"]):
        ax.legend(loc="upper right", fontsize=8, framealpha=0.85)


def plot_trajectories(runs, the_map, title, path):
    """Writes trajectory.png: one panel per run.

    Args:
        runs: a list of (name, data) tuples.
        the_map: (image, extent) from load_map, or None.
        title: a figure title, or None.
        path: the PNG to write.
    """
    fig, axes = plt.subplots(1, len(runs), figsize=(5.0 * len(runs), 5.2), squeeze=False)
    for ax, (name, data) in zip(axes[0], runs):
        plot_run_trajectory(ax, name, data, the_map)
    save(fig, title, path)


def plot_errors(runs, summaries, title, path):
    """Writes errors.png: x, y and heading error over t, one line per run.

    Args:
        runs: a list of (name, data) tuples.
        summaries: a dict of run name -> summary dict.
        title: a figure title, or None.
        path: the PNG to write.
    """
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    labels = ["x error [m]", "y error [m]", "heading error [deg]"]
    for k, (name, data) in enumerate(runs):
        series = [data["err_x"], data["err_y"], np.degrees(data["err_theta"])]
        for ax, values in zip(axes, series):
            label = name if len(data["t"]) else f"{name} (no data)"
            ax.plot(data["t"], values, "-", color=run_color(k), lw=1.0, label=label)
            conv = summaries[name]["converge_s"]
            if conv is not None:
                ax.axvline(conv, linestyle=":", color=run_color(k), lw=1.2)
    for ax, label in zip(axes, labels):
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        if not any(len(d["t"]) for _, d in runs):
            no_data(ax)
    axes[-1].set_xlabel("t [s] (dotted: convergence)")
    axes[0].legend(loc="upper right", fontsize=8, ncol=min(len(runs), MAX_COLUMNS_PER_FIGURE))
    save(fig, title, path)


def plot_ess(runs, title, path):
    """Writes ess.png: ESS / N over t, one line per run that has it.

    Args:
        runs: a list of (name, data) tuples.
        title: a figure title, or None.
        path: the PNG to write.
    """
    fig, ax = plt.subplots(figsize=(10, 4))
    plotted = 0
    for k, (name, data) in enumerate(runs):
        frac = ess_fraction(data)
        if np.isfinite(frac).any():
            ax.plot(data["t"], frac, "-", color=run_color(k), lw=1.0, label=name)
            plotted += 1
    ax.set_xlabel("t [s]")
    ax.set_ylabel("ESS / N")
    ax.set_ylim(0.0, 1.05)
    ax.grid(True, alpha=0.3)
    if plotted:
        ax.legend(loc="lower right", fontsize=8, ncol=min(plotted, MAX_COLUMNS_PER_FIGURE))
    else:
        no_data(ax)
    save(fig, title, path)


def save(fig, title, path):
    """Adds the optional title, saves a figure as PNG and closes it.

    Args:
        fig: a matplotlib figure.
        title: a figure title, or None.
        path: the PNG to write.
    """
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


# ----------------------------------------------------------------------------------------------
# Command line


def parse_args(argv):
    """Parses the command line.

    Args:
        argv: the arguments without the program name.

    Returns:
        An argparse.Namespace.
    """
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--run", action="append", required=True, metavar="NAME=PATH.csv",
                        help="a run to report (repeat for several, reported in this order)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument("--map", metavar="MAP.yaml", help="map_server yaml to draw underneath")
    parser.add_argument("--converge-xy", type=float, default=0.10, help="metres (0.10)")
    parser.add_argument("--converge-yaw", type=float, default=0.05, help="radians (0.05)")
    parser.add_argument("--converge-hold", type=float, default=1.0, help="seconds (1.0)")
    parser.add_argument("--title", help="title for the plots and the table")
    return parser.parse_args(argv)


def load_runs(run_args):
    """Parses the --run arguments and loads their CSVs.

    Args:
        run_args: the list of 'NAME=PATH' strings.

    Returns:
        A list of (name, data) tuples, in order.

    Raises:
        ReportError: on a bad argument, a repeated name or an unloadable CSV.
    """
    runs = []
    for text in run_args:
        name, path = parse_run_arg(text)
        if any(name == other for other, _ in runs):
            raise ReportError(f"run name '{name}' given twice")
        runs.append((name, load_run(path)))
    return runs


def report(args):
    """Produces every output for parsed arguments.

    Args:
        args: the parsed command line.

    Returns:
        The dict of run name -> summary dict.

    Raises:
        ReportError: on bad input.
    """
    runs = load_runs(args.run)
    the_map = load_map(args.map) if args.map else None
    os.makedirs(args.out, exist_ok=True)
    summaries = {name: summarize(data, args.converge_xy, args.converge_yaw, args.converge_hold)
                 for name, data in runs}
    write_summary(summaries, args.out)
    for name, data in runs:
        write_tum_files(name, data, args.out)
    plot_trajectories(runs, the_map, args.title, os.path.join(args.out, "trajectory.png"))
    plot_errors(runs, summaries, args.title, os.path.join(args.out, "errors.png"))
    plot_ess(runs, args.title, os.path.join(args.out, "ess.png"))
    return summaries


def main(argv=None):
    """Runs the report; returns the process exit code.

    Args:
        argv: the arguments without the program name (default: sys.argv[1:]).

    Returns:
        0 on success, 2 on bad input.
    """
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        summaries = report(args)
    except ReportError as e:
        print(f"mcl_report: error: {e}", file=sys.stderr)
        return 2
    if args.title:
        print(args.title)
    print(format_table(summaries))
    return 0


if __name__ == "__main__":
    sys.exit(main())
