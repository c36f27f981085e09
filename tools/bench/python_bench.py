#!/usr/bin/env python3
"""The Python package's speed (BENCHMARKS.md, "Python"), in one run, alternating the contenders.

1. The 1080p Phong grid rendered from Python: `illum.render` as a caller sees it (the call,
   the render handed to the pool while the caller watches for Ctrl-C, the hand-over) against
   the library's render called as a Rust program calls it (`illum::render`, timed inside the
   extension) and the hand-over to NumPy (timed there); and both at 1×1, where the render is
   nothing and what is left is the cost of a call.
2. 1,000,000 points shaded in float32 with the lecture's Phong equation: `illum.shade` (the
   renderer's batched kernel; all threads and one) against the same formula written as plain
   float32 NumPy expressions on the same arrays; the two results are checked to agree.

Medians of RUNS (default 11) alternating runs. Needs the package installed (pip install
./crates/illum-py). Usage: python tools/bench/python_bench.py [--runs N]
"""

import argparse
import os
import platform
import statistics
import time

import numpy as np

import illum
from illum import _illum


def median_ms(xs):
    return 1e3 * statistics.median(xs)


def numpy_phong(N, L, V, n, k_a, k_d, k_s, O_d, O_s, I_a, I_p):
    """The lecture's equation in float32 NumPy, as one would write it from the formula."""
    NL = np.sum(N * L, axis=-1)
    NV = np.sum(N * V, axis=-1)
    LV = np.sum(L * V, axis=-1)
    RV = 2 * NL * NV - LV                                   # R·V, R = 2N(N·L) − L
    S = np.where(NL > 0, np.maximum(RV, 0) ** n, 0)          # max(R·V, 0)^n, 0 where N·L ≤ 0
    diffuse = np.maximum(NL, 0)
    return k_a * I_a * O_d + I_p * (k_d * O_d * diffuse[:, None] + k_s * O_s * S[:, None])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=11)
    ap.add_argument("--points", type=int, default=1_000_000)
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"Python {platform.python_version()}, NumPy {np.__version__}, illum {illum.__version__}")

    scene = illum.Scene.phong_grid()
    total, lib, hand = [], [], []
    illum.render(scene, width=1920, height=1080)             # warm-up
    for _ in range(args.runs):
        t = time.perf_counter()
        image = illum.render(scene, width=1920, height=1080)
        total.append(time.perf_counter() - t)
        del image
        image, rendered, handed = _illum.render_timed(scene, width=1920, height=1080)
        del image           # each film freed before the next render, in both
        lib.append(rendered)
        hand.append(handed)
    print(f"render 1920x1080 Phong grid: illum.render {median_ms(total):.2f} ms; "
          f"library render {median_ms(lib):.2f} ms + hand-over {1e3 * statistics.median(hand):.4f} ms "
          f"= {median_ms(lib) + 1e3 * statistics.median(hand):.2f} ms; "
          f"difference {median_ms(total) - median_ms(lib) - 1e3 * statistics.median(hand):+.2f} ms")

    # The fixed cost of a call, where the render is nothing: a 1×1 image, many times.
    small_py, small_lib = [], []
    for _ in range(20 * args.runs):
        t = time.perf_counter()
        image = illum.render(scene, width=1, height=1)
        small_py.append(time.perf_counter() - t)
        del image
        t = time.perf_counter()
        image, _, _ = _illum.render_timed(scene, width=1, height=1)
        small_lib.append(time.perf_counter() - t)
        del image
    print(f"render 1x1 (the cost of a call): illum.render {1e6 * statistics.median(small_py):.1f} us, "
          f"the library's render and hand-over called directly {1e6 * statistics.median(small_lib):.1f} us")

    rng = np.random.default_rng(22)

    def unit(m):
        v = rng.normal(size=(m, 3)).astype(np.float32)
        return v / np.linalg.norm(v, axis=1, keepdims=True)

    m = args.points
    N, L, V = unit(m), unit(m), unit(m)
    f = np.float32
    coef = dict(n=f(27), k_a=f(0.1), k_d=f(0.45), k_s=f(0.5))
    O_d, O_s = np.array([0.9, 0.6, 0.2], f), np.array([1, 1, 1], f)
    I_a, I_p = f(1), f(1)
    a = illum.shade(N, L, V, O_d=O_d, O_s=O_s, I_a=1.0, I_p=1.0, **coef)
    b = numpy_phong(N, L, V, O_d=O_d, O_s=O_s, I_a=I_a, I_p=I_p, **coef)
    assert a.dtype == b.dtype == np.float32 and a.shape == b.shape
    err = float(np.abs(a - b).max())
    assert err < 1e-4, err
    t_all, t_one, t_np = [], [], []
    for _ in range(args.runs):
        t = time.perf_counter()
        illum.shade(N, L, V, O_d=O_d, O_s=O_s, **coef)
        t_all.append(time.perf_counter() - t)
        t = time.perf_counter()
        illum.shade(N, L, V, O_d=O_d, O_s=O_s, threads=1, **coef)
        t_one.append(time.perf_counter() - t)
        t = time.perf_counter()
        numpy_phong(N, L, V, O_d=O_d, O_s=O_s, I_a=I_a, I_p=I_p, **coef)
        t_np.append(time.perf_counter() - t)
    print(f"shade {m} points float32 (Phong, n = 27): illum.shade {median_ms(t_all):.2f} ms "
          f"({os.cpu_count()} threads), {median_ms(t_one):.2f} ms (1 thread); NumPy "
          f"{median_ms(t_np):.2f} ms; NumPy / illum = {statistics.median(t_np) / statistics.median(t_all):.1f}x "
          f"({statistics.median(t_np) / statistics.median(t_one):.1f}x on 1 thread); "
          f"max |difference| {err:.2e}")


if __name__ == "__main__":
    main()
