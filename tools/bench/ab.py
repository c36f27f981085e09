#!/usr/bin/env python3
"""Time whole `illum render` commands of two or more binaries in turns (A B A B ...), so that a
noisy machine slows them alike, and print each binary's median wall-clock time.

    python3 tools/bench/ab.py SCENE.toml BINARY [BINARY ...] [--runs 21] [--threads 2]

Each run is `BINARY render SCENE -o OUT.png --threads T -q` (stdout and stderr discarded), timed
with time.perf_counter around subprocess.run; OUT.png goes to a temporary directory. Exit
status 1 if a render fails.
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scene")
    p.add_argument("binaries", nargs="+")
    p.add_argument("--runs", type=int, default=21)
    p.add_argument("--threads", type=int, default=2)
    a = p.parse_args()
    times = {b: [] for b in a.binaries}
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out.png")
        for _ in range(a.runs):
            for b in a.binaries:
                cmd = [b, "render", a.scene, "-o", out, "--threads", str(a.threads), "-q"]
                t0 = time.perf_counter()
                r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                times[b].append(time.perf_counter() - t0)
                if r.returncode != 0:
                    print(f"{b} failed with exit status {r.returncode}", file=sys.stderr)
                    return 1
    for b, v in times.items():
        print(f"{b}: median {statistics.median(v) * 1e3:.1f} ms, min {min(v) * 1e3:.1f} ms "
              f"({a.runs} runs, {a.threads} threads)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
