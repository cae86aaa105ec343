#!/usr/bin/env python3
"""Draws a bag's laser scans projected from a pose estimate over the map, to a PNG.

usage: plot_scan_overlay.py --bag IN.bag --map MAP.yaml --estimate estimate.tum --out OUT.png
           [--every 5] [--laser-offset x,y,yaw] [--zoom x0,x1,y0,y1] [--title TEXT]

Evidence that an estimate is right where no ground truth exists: if the poses are right, the
scan end points fall on the map's walls. The figure has two panels: the whole map (occupied
cells dark grey, free white, unknown light grey) with the estimated trajectory and the end
points of every N-th scan, coloured by time; and a zoom on one region (--zoom, or by default
a 16 m square around the trajectory point where the most end points fall).

Inputs:
    --bag        sensor_msgs/LaserScan on /scan (or --scan-topic); the laser's pose in
                 base_link from the bag's /tf_static (the transform whose child is the scan's
                 frame_id), unless --laser-offset gives it.
    --map        map_server yaml with a PGM (P5) or any image matplotlib reads.
    --estimate   TUM trajectory `t x y z qx qy qz qw` of base_link in the map frame, as
                 mcl_replay --out DIR writes it (DIR/estimate.tum). Each scan is projected
                 from the estimate interpolated at its stamp; scans more than --max-gap
                 seconds from the nearest estimate are left out.

The title gives the agreement: the fraction of the drawn end points (finite readings below
range_max) that fall within 2 cells (Euclidean, cell centre to cell centre) of an occupied
cell; end points outside the map count as not agreeing. It is also printed, as a JSON line.
"""

import argparse
import json
import math
import os
import sys

import numpy as np

import map_io

NEAR_CELLS = 2.0  # an end point agrees if its cell is within this many cells of an occupied one


def world_to_cell(points, resolution, origin, height):
    """Map cells (row, column) of world points, row 0 at the top.

    Args:
        points: array [n, 2] of (x, y) [m].
        resolution: [m].
        origin: (x, y) of the lower-left corner [m].
        height: rows in the map.

    Returns:
        (rows, columns), int arrays; may lie outside the map.
    """
    col = np.floor((points[:, 0] - origin[0]) / resolution).astype(int)
    row = height - 1 - np.floor((points[:, 1] - origin[1]) / resolution).astype(int)
    return row, col


def agreement_mask(points, near, resolution, origin):
    """Which points fall on a cell of NEAR (points outside the map do not).

    Args:
        points: array [n, 2] (x, y) [m].
        near: bool array [row, column], row 0 at the top.
        resolution: [m].
        origin: (x, y) [m].

    Returns:
        bool array [n].
    """
    h, w = near.shape
    row, col = world_to_cell(points, resolution, origin, h)
    inside = (row >= 0) & (row < h) & (col >= 0) & (col < w)
    ok = np.zeros(len(points), dtype=bool)
    ok[inside] = near[row[inside], col[inside]]
    return ok


def read_tum(path):
    """Reads a TUM trajectory, keeping the planar part.

    Args:
        path: file of lines `t x y z qx qy qz qw` (# comments and blank lines skipped).

    Returns:
        (t, poses): t [n] sorted, poses [n, 3] of (x, y, yaw).
    """
    rows = []
    with open(path) as f:
        lines = f.read().splitlines()
    for line in lines:
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        v = [float(s) for s in line.split()]
        if len(v) != 8:
            raise ValueError(f"{path}: expected 8 numbers per line, got {len(v)}")
        t, x, y, _, qx, qy, qz, qw = v
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        rows.append((t, x, y, yaw))
    if not rows:
        raise ValueError(f"{path}: no poses")
    a = np.array(sorted(rows))
    return a[:, 0], a[:, 1:]


def interpolate_pose(t, poses, stamp, max_gap):
    """The pose at STAMP, linear between the neighbouring estimates (yaw the short way).

    Args:
        t: sorted times [n].
        poses: [n, 3] (x, y, yaw).
        stamp: query time.
        max_gap: the nearest estimate must be at most this far from STAMP [s].

    Returns:
        (x, y, yaw), or None if no estimate is within max_gap.
    """
    i = int(np.searchsorted(t, stamp))
    nearest = min(abs(t[j] - stamp) for j in (i - 1, i) if 0 <= j < len(t))
    if nearest > max_gap:
        return None
    if i == 0 or i == len(t):
        return tuple(poses[0 if i == 0 else -1])
    t0, t1 = t[i - 1], t[i]
    f = 0.0 if t1 <= t0 else (stamp - t0) / (t1 - t0)
    p0, p1 = poses[i - 1], poses[i]
    dyaw = math.atan2(math.sin(p1[2] - p0[2]), math.cos(p1[2] - p0[2]))
    yaw = p0[2] + f * dyaw
    return (p0[0] + f * (p1[0] - p0[0]), p0[1] + f * (p1[1] - p0[1]),
            math.atan2(math.sin(yaw), math.cos(yaw)))


def scan_endpoints(pose, laser, ranges, angle_min, angle_increment, range_min, range_max):
    """World end points of one scan's valid readings.

    Args:
        pose: base_link in the map (x, y, yaw).
        laser: laser in base_link (x, y, yaw).
        ranges: readings [m]; non-finite ones and those outside [range_min, range_max) dropped.
        angle_min: bearing of the first reading in the laser frame [rad].
        angle_increment: [rad].
        range_min: [m].
        range_max: [m].

    Returns:
        array [k, 2] of (x, y).
    """
    r = np.asarray(ranges, dtype=float)
    bearing = angle_min + angle_increment * np.arange(len(r))
    valid = np.isfinite(r) & (r >= range_min) & (r < range_max)
    x, y, yaw = pose
    lx = x + laser[0] * math.cos(yaw) - laser[1] * math.sin(yaw)
    ly = y + laser[0] * math.sin(yaw) + laser[1] * math.cos(yaw)
    a = yaw + laser[2] + bearing[valid]
    return np.column_stack((lx + r[valid] * np.cos(a), ly + r[valid] * np.sin(a)))


def parse_triple(text, flag, n=3):
    """Parses "a,b,c" into N floats."""
    v = [float(s) for s in text.split(",")]
    if len(v) != n or not all(math.isfinite(a) for a in v):
        raise argparse.ArgumentTypeError(f"{flag} needs {n} comma-separated numbers")
    return tuple(v)


def read_bag(path, topic, every):
    """Reads every N-th scan and the laser's static transform.

    Args:
        path: bag file.
        topic: LaserScan topic.
        every: keep scans 0, N, 2N, ...

    Returns:
        (scans, laser): scans a list of dicts (stamp, ranges, angle_min, angle_increment,
        range_min, range_max, frame); laser (x, y, yaw) or None if no /tf_static for the
        scans' frame.
    """
    import rosbag
    scans, statics, k = [], {}, 0
    with rosbag.Bag(path) as bag:
        for tp, msg, _ in bag.read_messages(topics=[topic, "/tf_static"]):
            if tp == "/tf_static":
                for tr in msg.transforms:
                    q = tr.transform.rotation
                    statics[tr.child_frame_id.lstrip("/")] = (
                        tr.transform.translation.x, tr.transform.translation.y,
                        math.atan2(2.0 * (q.w * q.z + q.x * q.y),
                                   1.0 - 2.0 * (q.y * q.y + q.z * q.z)))
                continue
            if k % every == 0:
                scans.append({"stamp": msg.header.stamp.to_sec(), "ranges": msg.ranges,
                              "angle_min": msg.angle_min,
                              "angle_increment": msg.angle_increment,
                              "range_min": msg.range_min, "range_max": msg.range_max,
                              "frame": msg.header.frame_id.lstrip("/")})
            k += 1
    laser = statics.get(scans[0]["frame"]) if scans else None
    return scans, laser


def busiest_window(points, size):
    """A SIZE x SIZE window (x0, x1, y0, y1) centred on the SIZE-grid cell with most points."""
    cells = np.floor(points / size).astype(int)
    keys, counts = np.unique(cells, axis=0, return_counts=True)
    cx, cy = (keys[np.argmax(counts)] + 0.5) * size
    return (cx - size / 2, cx + size / 2, cy - size / 2, cy + size / 2)


def draw(m, traj, points, times, agree, zoom, title, out, dpi):
    """Renders the two panels to OUT."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    occ, free, res, (ox, oy) = m["occupied"], m["free"], m["resolution"], m["origin"]
    h, w = occ.shape
    shade = np.full(occ.shape, 0.82)
    shade[free] = 1.0
    shade[occ] = 0.35
    extent = (ox, ox + w * res, oy, oy + h * res)
    known = np.argwhere(occ | free)
    if len(known):
        r0, c0 = known.min(axis=0)
        r1, c1 = known.max(axis=0)
        full = (ox + (c0 - 5) * res, ox + (c1 + 6) * res,
                oy + (h - r1 - 6) * res, oy + (h - r0 + 5) * res)
    else:
        full = extent
    # the whole map on top, the zoom below, each as high as its window's aspect asks
    aspect = [(win[3] - win[2]) / (win[1] - win[0]) for win in (full, zoom)]
    width = 10.0
    fig, axes = plt.subplots(2, 1, figsize=(width, 1.2 + 0.82 * width * sum(aspect)),
                             gridspec_kw={"height_ratios": aspect}, layout="constrained")
    t0 = times.min() if len(times) else 0.0
    for ax, window, size in ((axes[0], full, 0.8), (axes[1], zoom, 4.0)):
        ax.imshow(shade, cmap="gray", vmin=0, vmax=1, extent=extent, interpolation="nearest")
        sc = ax.scatter(points[:, 0], points[:, 1], c=times - t0, s=size * 0.4, lw=0,
                        cmap="plasma", rasterized=True)
        ax.plot(traj[:, 0], traj[:, 1], "-", color="#1f9e3a", lw=1.2, label="estimate")
        ax.set_xlim(window[0], window[1])
        ax.set_ylim(window[2], window[3])
        ax.set_aspect("equal")
        ax.set_ylabel("y [m]")
    axes[1].set_xlabel("x [m] (map frame)")
    x0, x1, y0, y1 = zoom
    axes[0].plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], "-", color="#1f5fbf", lw=1.0)
    axes[0].legend(loc="lower left", fontsize=8)
    axes[1].set_title("zoom on the blue box", fontsize=9)
    cb = fig.colorbar(sc, ax=axes, shrink=0.6, pad=0.01)
    cb.set_label("scan time [s]")
    fig.suptitle(f"{title}\nagreement {agree:.2f}: fraction of {len(points)} end points "
                 f"within {NEAR_CELLS:g} cells of an occupied cell", fontsize=10)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[1],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bag", required=True, help="bag with LaserScan messages")
    parser.add_argument("--map", required=True, help="map_server yaml")
    parser.add_argument("--estimate", required=True, help="TUM trajectory (estimate.tum)")
    parser.add_argument("--out", required=True, help="output PNG")
    parser.add_argument("--every", type=int, default=5, help="draw every N-th scan")
    parser.add_argument("--scan-topic", default="/scan")
    parser.add_argument("--laser-offset", type=lambda s: parse_triple(s, "--laser-offset"),
                        help="laser in base_link x,y,yaw [m, m, rad] (default: /tf_static)")
    parser.add_argument("--zoom", type=lambda s: parse_triple(s, "--zoom", 4),
                        help="zoom panel x0,x1,y0,y1 [m] (default: 16 m around most points)")
    parser.add_argument("--max-gap", type=float, default=0.5,
                        help="largest scan-to-estimate time gap [s]")
    parser.add_argument("--title", default=None)
    parser.add_argument("--dpi", type=int, default=90)
    args = parser.parse_args(argv)
    if args.every < 1:
        parser.error("--every must be >= 1")

    m = map_io.load_trinary(args.map)
    t_est, poses = read_tum(args.estimate)
    scans, laser = read_bag(args.bag, args.scan_topic, args.every)
    if args.laser_offset is not None:
        laser = args.laser_offset
    if laser is None:
        print("plot_scan_overlay: no /tf_static for the scans' frame: give --laser-offset",
              file=sys.stderr)
        return 2
    chunks, times, skipped = [], [], 0
    for s in scans:
        pose = interpolate_pose(t_est, poses, s["stamp"], args.max_gap)
        if pose is None:
            skipped += 1
            continue
        p = scan_endpoints(pose, laser, s["ranges"], s["angle_min"], s["angle_increment"],
                           s["range_min"], s["range_max"])
        chunks.append(p)
        times.append(np.full(len(p), s["stamp"]))
    if not chunks:
        print("plot_scan_overlay: no scan within --max-gap of the estimate", file=sys.stderr)
        return 1
    points, times = np.concatenate(chunks), np.concatenate(times)
    near = map_io.dilate(m["occupied"], NEAR_CELLS)
    ok = agreement_mask(points, near, m["resolution"], m["origin"])
    agree = float(ok.mean()) if len(ok) else float("nan")
    zoom = args.zoom or busiest_window(points, 16.0)
    title = args.title or (f"{os.path.basename(args.bag)} on {os.path.basename(args.map)}: "
                           f"every {args.every}. scan from {args.estimate}")
    draw(m, poses, points, times, agree, zoom, title, args.out, args.dpi)
    print(json.dumps({"tool": "plot_scan_overlay", "scans": len(chunks), "skipped": skipped,
                      "points": int(len(points)), "agreement": round(agree, 4),
                      "near_cells": NEAR_CELLS, "out": args.out}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
