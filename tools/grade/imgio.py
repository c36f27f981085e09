"""Reading 8-bit PNGs (through tools/bench/compare_images.py: zlib and the PNG filters, no
Pillow) and binary PPMs into NumPy arrays."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "bench"))
import compare_images  # noqa: E402


def read_png(path):
    """An (H, W, 3) uint8 array from an 8-bit non-interlaced PNG, decoded by
    tools/bench/compare_images.py (the project's one PNG reader for scripts)."""
    w, h, rgb = compare_images.read_png(path)
    return np.frombuffer(rgb, dtype=np.uint8).reshape(h, w, 3).copy()


def read_ppm(path):
    with open(path, "rb") as fh:
        data = fh.read()
    if data[:2] != b"P6":
        raise ValueError(f"{path}: not a binary PPM")
    fields, pos = [], 2
    while len(fields) < 3:
        while data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            while data[pos:pos + 1] not in (b"\n", b""):
                pos += 1
            continue
        start = pos
        while not data[pos:pos + 1].isspace():
            pos += 1
        fields.append(int(data[start:pos]))
    w, h, _ = fields
    pos += 1
    return np.frombuffer(data[pos:pos + w * h * 3], dtype=np.uint8).reshape(h, w, 3).copy()


def read_image(path):
    with open(path, "rb") as fh:
        magic = fh.read(2)
    return read_ppm(path) if magic == b"P6" else read_png(path)
