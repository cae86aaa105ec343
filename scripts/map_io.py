#!/usr/bin/env python3
"""Reads and writes occupancy maps as map_server pairs (PGM + yaml), shared by the map scripts."""

import math
import os

import numpy as np
import yaml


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


def read_pgm(path):
    """Reads a binary (P5) PGM with 8-bit samples.

    Args:
        path: file path.

    Returns:
        uint8 array [row, column], row 0 at the top of the image.
    """
    with open(path, "rb") as f:
        data = f.read()
    tokens, pos = [], 0
    while len(tokens) < 4:
        while data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        start = pos
        while not data[pos:pos + 1].isspace():
            pos += 1
        tokens.append(data[start:pos])
    if tokens[0] != b"P5":
        raise ValueError(f"{path}: not a binary PGM (P5)")
    width, height, maxval = (int(t) for t in tokens[1:])
    if maxval > 255:
        raise ValueError(f"{path}: 16-bit PGM not supported")
    pixels = np.frombuffer(data, dtype=np.uint8, count=width * height, offset=pos + 1)
    return pixels.reshape(height, width)


def load_trinary(yaml_path):
    """Loads a map_server map and classifies its cells as map_server does (trinary).

    Args:
        yaml_path: the map's yaml.

    Returns:
        dict: "occupied" and "free" bool arrays [row, column] with row 0 at the largest y
        (image orientation), "resolution" [m], "origin" (x, y) of the lower-left corner [m].
    """
    with open(yaml_path) as f:
        meta = yaml.safe_load(f)
    image = os.path.join(os.path.dirname(os.path.abspath(yaml_path)), meta["image"])
    if image.lower().endswith(".pgm"):
        pixels = read_pgm(image).astype(float)
    else:
        import matplotlib.image as mpimg
        img = mpimg.imread(image)
        if img.ndim == 3:
            img = img[..., :3].mean(axis=2)
        pixels = img * 255.0 if img.max() <= 1.0 else img.astype(float)
    p = pixels / 255.0 if meta.get("negate", 0) else (255.0 - pixels) / 255.0
    if float(meta.get("origin", [0, 0, 0])[2]) != 0.0:
        raise ValueError(f"{yaml_path}: rotated map origins are not supported")
    return {"occupied": p > float(meta["occupied_thresh"]),
            "free": p < float(meta["free_thresh"]),
            "resolution": float(meta["resolution"]),
            "origin": (float(meta["origin"][0]), float(meta["origin"][1]))}


def dilate(mask, radius):
    """Marks every cell within RADIUS cells (Euclidean, centre to centre) of a set cell.

    Args:
        mask: bool array.
        radius: in cells, >= 0.

    Returns:
        bool array of mask's shape.
    """
    r = int(math.floor(radius))
    h, w = mask.shape
    padded = np.zeros((h + 2 * r, w + 2 * r), dtype=bool)
    padded[r:r + h, r:r + w] = mask
    out = np.zeros_like(mask)
    for dr in range(-r, r + 1):
        for dc in range(-r, r + 1):
            if dr * dr + dc * dc <= radius * radius:
                out |= padded[r + dr:r + dr + h, r + dc:r + dc + w]
    return out
