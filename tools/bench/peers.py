#!/usr/bin/env python3
"""Time illum against POV-Ray 3.7 on the benchmark scenes, then check that the images agree.

    python3 tools/bench/peers.py [--runs 5] [--threads 2] [--width W --height H] [--keep]
                                 [--no-build] [SCENE.toml ...]

For each scene: translate it with tools/bench/to_pov.py, then time the whole command of each
renderer, alternating which goes first, --runs times each:

    illum:   target/release/illum render SCENE -o OUT.png --threads T --quiet [--width W --height H]
    POV-Ray: povray +ISCENE.pov +OOUT.png +WW +HH +FN -D -A File_Gamma=1.0 +WTT -V

(wall clock, time.perf_counter around subprocess.run, and the child's CPU time, user + sys,
from getrusage; stdout and stderr discarded). Prints the median and min of each, the ratio of
the wall-clock medians (POV-Ray / illum) and the CPU medians, then compares the images
of the first run with tools/bench/compare_images.py (share of pixels within 1/255). The images
of every run are kept in a temporary directory (printed; removed at the end unless --keep).

Default scenes: benches/scenes/spheres-1000-peer.toml, benches/scenes/spheres-1000-glass.toml and
benches/scenes/phong-grid-1080p.toml (scenes/phong-grid.toml at 1920x1080 if that file is absent).
Also prints POV-Ray's fixed cost per command (an empty 1x1 scene): its front end idles about
0.7 s, which is part of the whole command and of the ratio.
Then the bunny with four lights (benches/scenes/bunny-4lights-1080p.toml) against Mesa's
llvmpipe drawing the same view through OSMesa (tools/bench/llvmpipe_bunny.py, LP_NUM_THREADS
= --threads): llvmpipe's draw (clear + draw + glFinish) and draw + readback against illum's
"rendered in" (visibility and shading, the rasterizer backend and the ray caster; a fresh
process, its first frame), illum's median render in one process (`illum bench --backend B
--runs 11`: repeated frames, as llvmpipe's are timed after two warm-ups), and both whole
commands. --no-llvmpipe skips it.
Exit status: 0, or 1 if any render failed. Image disagreement is reported, not fatal (the known
differences are described in tools/bench/to_pov.py).
"""
import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
import compare_images  # noqa: E402
import to_pov  # noqa: E402


def cargo_target_dir():
    """The folder cargo builds into (CARGO_TARGET_DIR, a config's target-dir, or target/)."""
    out = subprocess.run(["cargo", "metadata", "--format-version", "1", "--no-deps"], cwd=ROOT,
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out)["target_directory"]


def scene_size(path, width, height):
    import tomllib
    with open(path, "rb") as fh:
        img = tomllib.load(fh).get("image", {})
    return width or int(img.get("width", 512)), height or int(img.get("height", 512))


def run(cmd, cpu=None):
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    t = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr.decode()[-2000:]}")
    if cpu is not None:
        cpu.append((r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime))
    return t


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenes", nargs="*")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--width", type=int)
    ap.add_argument("--height", type=int)
    ap.add_argument("--keep", action="store_true", help="keep the temporary directory")
    ap.add_argument("--no-build", action="store_true", help="do not run cargo build")
    ap.add_argument("--povray", default="povray")
    ap.add_argument("--no-llvmpipe", action="store_true", help="skip the llvmpipe comparison")
    a = ap.parse_args()

    if not a.no_build:
        subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "illum"], cwd=ROOT,
                       check=True)
    illum = os.path.join(cargo_target_dir(), "release", "illum")
    scenes = []
    if a.scenes:
        scenes = [(s, None, None) for s in a.scenes]
    else:
        b = os.path.join(ROOT, "benches", "scenes")
        scenes = [(os.path.join(b, "spheres-1000-peer.toml"), None, None),
                  (os.path.join(b, "spheres-1000-glass.toml"), None, None)]
        grid = os.path.join(b, "phong-grid-1080p.toml")
        if os.path.exists(grid):
            scenes.append((grid, None, None))
        else:
            scenes.append((os.path.join(ROOT, "scenes", "phong-grid.toml"), 1920, 1080))

    tmp = tempfile.mkdtemp(prefix="illum-peers-")
    print(f"images in {tmp}")
    # POV-Ray's fixed cost: an empty scene at 1 x 1 (its front end idles ~0.7 s per command).
    empty = os.path.join(tmp, "empty.pov")
    with open(empty, "w") as fh:
        fh.write("#version 3.7;\nglobal_settings { assumed_gamma 1.0 }\n"
                 "camera { location <0, 0, -5> look_at 0 }\n")
    try:
        fixed = statistics.median(
            run([a.povray, f"+I{empty}", f"+O{os.path.join(tmp, 'empty.png')}", "+W1", "+H1",
                 "+FN", "-D", "-A", f"+WT{a.threads}", "-V"]) for _ in range(3))
        print(f"POV-Ray fixed cost (empty scene, 1x1, median of 3): {fixed:.3f} s")
    except RuntimeError as e:
        print(f"POV-Ray does not run: {e}")
        sys.exit(1)
    rows = []
    failed = False
    for path, dw, dh in scenes:
        w, h = scene_size(path, a.width or dw, a.height or dh)
        name = os.path.splitext(os.path.basename(path))[0]
        if (dw, dh) != (None, None):
            name += f"-{w}x{h}"
        pov = os.path.join(tmp, name + ".pov")
        with open(path, "rb") as fh:
            import tomllib
            scene = tomllib.load(fh)
        try:
            text, _ = to_pov.translate(scene, w, h)
        except to_pov.Refuse as e:
            print(f"{name}: cannot translate exactly: {e}")
            continue
        with open(pov, "w") as fh:
            fh.write(text)
        size = [] if (a.width or dw) is None else ["--width", str(w), "--height", str(h)]
        times = {"illum": [], "povray": []}
        cpu = {"illum": [], "povray": []}
        try:
            for i in range(a.runs):
                oi = os.path.join(tmp, f"{name}-illum-{i}.png")
                op = os.path.join(tmp, f"{name}-povray-{i}.png")
                cmds = {
                    "illum": [illum, "render", path, "-o", oi, "--threads", str(a.threads),
                              "--quiet"] + size,
                    "povray": [a.povray, f"+I{pov}", f"+O{op}", f"+W{w}", f"+H{h}", "+FN", "-D",
                               "-A", "File_Gamma=1.0", f"+WT{a.threads}", "-V"],
                }
                if i == 0:
                    for k, c in cmds.items():
                        print(f"  {k}: {' '.join(c)}")
                order = ["illum", "povray"] if i % 2 == 0 else ["povray", "illum"]
                for k in order:
                    times[k].append(run(cmds[k], cpu[k]))
        except RuntimeError as e:
            print(f"{name}: {e}")
            failed = True
            continue
        mi, mp = statistics.median(times["illum"]), statistics.median(times["povray"])
        r = compare_images.compare(os.path.join(tmp, f"{name}-illum-0.png"),
                                   os.path.join(tmp, f"{name}-povray-0.png"), 1,
                                   os.path.join(tmp, f"{name}-diff.png"))
        print(f"{name} ({w}x{h}, {a.runs} runs, {a.threads} threads): illum median "
              f"{mi:.3f} s (min {min(times['illum']):.3f}), POV-Ray median {mp:.3f} s "
              f"(min {min(times['povray']):.3f}), POV-Ray/illum = {mp / mi:.2f}; CPU (user+sys) "
              f"medians illum {statistics.median(cpu['illum']):.3f} s, POV-Ray "
              f"{statistics.median(cpu['povray']):.3f} s; "
              f"images: {r['within_pct']:.3f}% of pixels within 1/255, max {r['max_diff']}/255"
              + ("" if r["within_pct"] >= 99.9 else " (below 99.9%)"))
        sys.stdout.flush()
        rows.append((name, w, h, mi, mp, r["within_pct"], r["max_diff"]))

    print("\n| scene | size | illum median (s) | POV-Ray median (s) | POV-Ray / illum | "
          "pixels within 1/255 | max diff |")
    print("|---|---|---|---|---|---|---|")
    for name, w, h, mi, mp, pct, md in rows:
        print(f"| {name} | {w}x{h} | {mi:.3f} | {mp:.3f} | {mp / mi:.2f} | {pct:.3f}% | {md}/255 |")
    if not a.no_llvmpipe:
        failed |= llvmpipe(illum, a, tmp)
    if a.keep:
        print(f"kept {tmp}")
    else:
        shutil.rmtree(tmp)
    sys.exit(1 if failed else 0)


def llvmpipe(illum, a, tmp):
    """The bunny: illum's render time and whole command against llvmpipe's draw. True on failure."""
    import re
    try:
        import llvmpipe_bunny
    except Exception as e:  # PyOpenGL or OSMesa missing
        print(f"llvmpipe: cannot run ({e})")
        return True
    scene = os.path.join(ROOT, "benches", "scenes", "bunny-4lights-1080p.toml")
    out = os.path.join(tmp, "bunny-llvmpipe.png")
    m = llvmpipe_bunny.measure(scene, runs=11, threads=a.threads, wall_runs=3, output=out)
    rows = {}
    for backend in ["raster", "raytrace"]:
        rendered, walls = [], []
        for i in range(a.runs):
            t0 = time.perf_counter()
            p = subprocess.run([illum, "render", scene, "--backend", backend, "-o",
                                os.path.join(tmp, f"bunny-{backend}.png"), "--threads",
                                str(a.threads)], capture_output=True, text=True)
            walls.append(time.perf_counter() - t0)
            if p.returncode != 0:
                print(f"illum failed: {p.stderr}")
                return True
            rendered.append(float(re.search(r"rendered in (\d+) ms", p.stderr).group(1)) / 1e3)
        # In one process, as llvmpipe's frames are timed: `illum bench`'s median render.
        p = subprocess.run([illum, "bench", scene, "--backend", backend, "--runs", "11",
                            "--threads", str(a.threads), "--json", "--quiet"],
                           capture_output=True, text=True)
        if p.returncode != 0:
            print(f"illum bench failed: {p.stderr}")
            return True
        in_process = json.loads(p.stdout)["scenes"][0]["render_ms"] / 1e3
        rows[backend] = (statistics.median(rendered), statistics.median(walls), in_process)
    r = compare_images.compare(os.path.join(tmp, "bunny-raster.png"), out, 2, None)
    print(f"\nllvmpipe ({m['renderer']}, {m['version']}, LP_NUM_THREADS={a.threads}): draw "
          f"{m['draw_s'] * 1e3:.1f} ms, draw + readback {m['draw_readback_s'] * 1e3:.1f} ms, whole "
          f"process {m['whole_process_s']:.3f} s (Python start-up and OBJ parsing included); "
          f"images: {r['within_pct']:.3f}% of pixels within 2/255")
    print("\n| bunny, 4 lights, 1920x1080 | illum rendered in (ms) | llvmpipe draw + readback (ms) "
          "| llvmpipe / illum | illum in one process (ms) | llvmpipe / illum in one process "
          "| illum whole command (s) | llvmpipe whole process (s) |")
    print("|---|---|---|---|---|---|---|---|")
    dr = m['draw_readback_s']
    for backend, (rend, wall, warm) in rows.items():
        print(f"| illum --backend {backend} | {rend * 1e3:.1f} | {dr * 1e3:.1f} | {dr / rend:.2f} | "
              f"{warm * 1e3:.1f} | {dr / warm:.2f} | {wall:.3f} | {m['whole_process_s']:.3f} |")
    return False


if __name__ == "__main__":
    main()
