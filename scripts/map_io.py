#!/usr/bin/env python3
"""Writes occupancy maps as map_server pairs (PGM + yaml), shared by the map scripts."""

import os


def write_map(prefix, pixels, resolution, origin=(0.0, 0.0, 0.0), comment=None):
    """Writes a map_server pair PREFIX.pgm + PREFIX.yaml (trinary, thresholds 0.65 / 0.196).

    Args:
        prefix: output path without extension.
        pixels: uint8 array [row, column], row 0 at the top.
        resolution: metres per cell.
        origin: (x, y[, yaw]) of the lower-left pixel's corner [m, m, rad].
        comment: optional first line of the yaml.
    """
    height, width = pixels.shape
    yaw = origin[2] if len(origin) > 2 else 0.0
    with open(prefix + ".pgm", "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (width, height))
        f.write(pixels.tobytes())
    with open(prefix + ".yaml", "w") as f:
        if comment:
            f.write(f"# {comment}\n")
        f.write(f"image: {os.path.basename(prefix)}.pgm\nresolution: {resolution:g}\n"
                f"origin: [{origin[0]:.4f}, {origin[1]:.4f}, {yaw:.4f}]\nnegate: 0\n"
                "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n")
