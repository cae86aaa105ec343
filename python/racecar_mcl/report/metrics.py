"""mcl_report's statistics: convergence time, error statistics after convergence, timing,
the odometry-only drift, and the table printed to stdout (definitions: cli.py).
"""

import math

import numpy as np

from racecar_mcl import se2

TIME_EPS = 1e-9  # seconds, tolerance of the convergence window bounds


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
    map_odom = se2.compose(tuple(p[i] for p in gt), se2.inverse(odom0))
    return se2.compose(map_odom, odom), valid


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
        A dict with rmse_xy_m, p95_xy_m, max_xy_m, mean_abs_yaw_rad, p95_abs_yaw_rad,
        mean_abs_cross_track_m and p95_abs_cross_track_m (each None without finite data).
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
        "p95_abs_cross_track_m": stat(np.abs(data["cross_track"][rows]), p95, 4),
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


