#!/usr/bin/env python3
"""Evaluate `illum grade` on images of an independent renderer (wrong_renderer.py).

    python3 tools/grade/evaluate.py [--illum PATH] [--scenes A.toml ...] [--size 160x90]
            [--jobs 2] [--pairs 12] [--json OUT] [--keep DIR] [--no-povray]

For every scene: the correct image (with and without noise of +-1/255), illum's own render and
(with povray installed, for the phong grid) POV-Ray's must all be graded "match". Every
catalogued mistake, alone and in pairs, is rendered with noise; the ones that change the image
(more than 0.5 % of the pixels off by more than 2/255, the grader's match rule, before noise)
must be graded "mismatch" and diagnosed: singles by the first diagnosis, pairs by the first two.
Exit 1 unless detection >= 99 %, singles top-1 >= 90 %, pairs top-2 >= 70 % and no correct
image is flagged; 2 on a setup error.
"""
import argparse
import concurrent.futures as cf
import glob
import itertools
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
import zlib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
import wrong_renderer as wr  # noqa: E402
from imgio import read_image  # noqa: E402

# The single mistakes rendered on every scene (exponent-wrong with both directions).
SINGLES = [m for m in wr.MISTAKES if m != "exponent-wrong"] + ["exponent-wrong:2",
                                                               "exponent-wrong:0.5"]
THRESHOLDS = {"detection": 99.0, "singles_top1": 90.0, "pairs_top2": 70.0}


def base_id(m):
    """The catalogue id of a mistake as we or the grader write it ("exponent-wrong:2",
    "exponent-wrong (n × 4)")."""
    return re.split(r"[:\s(]", m.strip(), maxsplit=1)[0]


def changed(a, b):
    """The grader's match rule: more than 0.5 % of pixels off by more than 2/255."""
    d = np.abs(a.astype(int) - b.astype(int)).max(axis=2)
    return (d > 2).mean() > 0.005


def diff_stats(a, b):
    d = np.abs(a.astype(int) - b.astype(int)).max(axis=2)
    return float((d > 2).mean() * 100), int(d.max())


def add_noise(img, key):
    rng = np.random.default_rng(zlib.crc32(key.encode()))
    return np.clip(img.astype(int) + rng.integers(-1, 2, size=img.shape), 0, 255).astype(
        np.uint8)


def mistakes_dict(ms):
    return wr.parse_mistakes(list(ms))


def default_illum():
    try:
        out = subprocess.run(["cargo", "metadata", "--format-version", "1", "--no-deps"],
                             cwd=ROOT, capture_output=True, text=True, check=True).stdout
        target = json.loads(out)["target_directory"]
    except (OSError, subprocess.CalledProcessError, ValueError, KeyError):
        target = os.path.join(ROOT, "target")
    return os.path.join(target, "release", "illum")


# --- work done in worker processes ---------------------------------------------------------

# Mistakes of the bytes only: their images are the correct linear image, encoded otherwise.
ENCODING_ONLY = {"gamma-missing", "gamma-twice", "byte-overflow", "channels-bgr",
                 "image-flipped-y"}


def shading_part(ms):
    return tuple(m for m in ms if base_id(m) not in ENCODING_ONLY)


def linear_task(scene, w, h, ms, out_npy):
    """The mean linear image of the scene under the (non-encoding) mistakes ms."""
    r = wr.Renderer(wr.Scene(scene, w, h), mistakes_dict(ms))
    np.save(out_npy, r.render_linear())
    return out_npy


def encode(scene, w, h, ms, linear):
    r = wr.Renderer(wr.Scene(scene, w, h), mistakes_dict(ms))
    return r.encode(linear)


def scene_copy(scene, w, h, work):
    """A copy of the scene with its [image] size set and mesh paths made absolute (used only
    when the grader has no --set)."""
    folder = os.path.dirname(os.path.abspath(scene))
    text = open(scene, encoding="utf-8").read()
    text = re.sub(r'(?m)^(\s*path\s*=\s*)"([^"]*)"',
                  lambda m: f'{m.group(1)}"{os.path.join(folder, m.group(2))}"', text)
    lines, out, section, done = text.splitlines(), [], None, False
    for line in lines:
        s = line.strip()
        if s.startswith("["):
            if section == "image" and not done:
                out += [f"width = {w}", f"height = {h}"]
                done = True
            section = s.strip("[]").strip()
        if section == "image" and re.match(r"(width|height)\s*=", s):
            continue
        out.append(line)
    if not done:
        if section != "image":
            out.append("[image]")
        out += [f"width = {w}", f"height = {h}"]
    path = os.path.join(work, "scene-" + os.path.basename(scene))
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(out) + "\n")
    return path


def grade(illum, scene, student, w, h, has_set, work):
    cmd = [illum, "--threads", "1", "grade"]
    if has_set:
        cmd += [scene, student, "--json", "--set", f"image.width={w}", "--set",
                f"image.height={h}"]
    else:
        cmd += [scene_copy(scene, w, h, work), student, "--json"]
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.time() - t0
    try:
        return json.loads(p.stdout), dt, p.returncode, p.stderr[-2000:]
    except ValueError:
        return None, dt, p.returncode, (p.stdout[-1000:] + p.stderr[-2000:])


# --- judging -------------------------------------------------------------------------------

def diag_ids(d):
    return {base_id(x) for x in d.get("mistakes", []) + d.get("same_image_as", [])}


def to_flag(text):
    """Our flag for a mistake as the grader names it, or None."""
    b = base_id(text)
    if b == "exponent-wrong":
        m = re.search(r"([×÷x/*])\s*([\d.]+)", text)
        if m:
            f = float(m.group(2))
            return f"exponent-wrong:{f if m.group(1) in '×x*' else 1 / f}"
        return "exponent-wrong:2"
    if b == "fov-or-aspect-wrong":
        return "fov-or-aspect-wrong:aspect" if "aspect" in text else "fov-or-aspect-wrong:fov"
    return b if b in wr.MISTAKES else None


def summarize_diag(res, k=3):
    if res is None:
        return "no JSON"
    if res.get("verdict") != "mismatch":
        return f"verdict {res.get('verdict')} (pixels_off {res.get('pixels_off')}, " \
               f"edge {res.get('edge_pixels_off')}, max {res.get('max_difference')})"
    ds = res.get("diagnoses", [])[:k]
    if not ds:
        fit = res.get("fit", {}) or {}
        return (f"no diagnosis (pixels_off {res.get('pixels_off')}, edge "
                f"{res.get('edge_pixels_off')}, max {res.get('max_difference')}; fit "
                f"explained={fit.get('explained')} off={fit.get('off')} rms="
                f"{fit.get('rms', float('nan')):.4f})")
    parts = []
    for d in ds:
        name = "+".join(d.get("mistakes", [])) or d.get("id")
        if d.get("same_image_as"):
            name += "=" + "=".join(d["same_image_as"])
        parts.append(f"{name} ({d.get('confidence', 0):.2f})")
    return " | ".join(parts)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--illum", default=None, help="the illum binary with `grade`")
    ap.add_argument("--scenes", nargs="*", help="scene files (default: scenes/*.toml and tools/grade/scenes/*.toml)")
    ap.add_argument("--size", default="160x90")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--pairs", type=int, default=12,
                    help="pairs sampled per scene (deterministically); 0 = all")
    ap.add_argument("--json", dest="json_out")
    ap.add_argument("--keep", help="keep the images in this folder")
    ap.add_argument("--no-povray", action="store_true")
    ap.add_argument("--no-explain-failures", dest="explain_failures", action="store_false",
                    help="do not render the grader's wrong answers to compare with the truth")
    args = ap.parse_args()

    illum = args.illum or default_illum()
    if not os.path.exists(illum):
        print(f"evaluate: no illum binary at {illum}", file=sys.stderr)
        return 2
    helptext = subprocess.run([illum, "grade", "--help"], capture_output=True, text=True)
    if helptext.returncode != 0:
        print(f"evaluate: {illum} has no `grade`: {helptext.stderr.strip()[:300]}",
              file=sys.stderr)
        return 2
    has_set = "--set" in helptext.stdout
    w, h = map(int, args.size.lower().split("x"))
    scenes = args.scenes or (sorted(glob.glob(os.path.join(ROOT, "scenes", "*.toml"))) +
                             sorted(glob.glob(os.path.join(HERE, "scenes", "*.toml"))))
    scenes = [os.path.abspath(x) for x in scenes]
    work = args.keep or tempfile.mkdtemp(prefix="grade-eval-")
    os.makedirs(work, exist_ok=True)
    t_start = time.time()

    supported = []
    for s in scenes:
        try:
            wr.Scene(s, 4, 4)
            supported.append(s)
        except (wr.SceneError, KeyError) as e:
            print(f"skipping {s}: {e}")
    names = {s: os.path.splitext(os.path.basename(s))[0] for s in supported}

    pool = cf.ProcessPoolExecutor(max_workers=args.jobs)
    npy = lambda s, ms: os.path.join(work, f"{names[s]}--{'+'.join(ms) or 'correct'}.npy")

    # 1. correct and single-mistake renders (linear images of the shading mistakes, then
    #    every image encoded from the linear image of its shading part)
    linear = {}
    futs = {}
    for s in supported:
        for ms in {shading_part((m,)) for m in SINGLES} | {()}:
            futs[(s, ms)] = pool.submit(linear_task, s, w, h, ms, npy(s, ms))
    for k, f in futs.items():
        linear[k] = np.load(f.result())
    imgs = {}
    for s in supported:
        for ms in [()] + [(m,) for m in SINGLES]:
            imgs[(s, ms)] = encode(s, w, h, ms, linear[(s, shading_part(ms))])
    cases = []  # dicts: scene, kind, mistakes, student path
    skipped = {"unchanged_singles": [], "masked_pairs": 0, "unchanged_pairs": 0}
    single_changed = {}
    for s in supported:
        base = imgs[(s, ())]
        for kind, img in (("correct", base), ("correct+noise", add_noise(base, names[s]))):
            p = os.path.join(work, f"{names[s]}--{kind}.ppm")
            wr.write_ppm(p, img)
            cases.append(dict(scene=s, kind=kind, mistakes=[], student=p))
        p = os.path.join(work, f"{names[s]}--illum.png")
        subprocess.run([illum, "render", s, "-o", p, "--width", str(w), "--height", str(h),
                        "--quiet", "--threads", "1"], check=True)
        cases.append(dict(scene=s, kind="illum", mistakes=[], student=p))
        ch = []
        for m in SINGLES:
            img = imgs[(s, (m,))]
            if changed(img, base):
                ch.append(m)
                p = os.path.join(work, f"{names[s]}--{m}.ppm")
                wr.write_ppm(p, add_noise(img, names[s] + m))
                cases.append(dict(scene=s, kind="single", mistakes=[m], student=p))
            else:
                skipped["unchanged_singles"].append(f"{names[s]}:{m}")
        single_changed[s] = ch

    # POV-Ray's image of the phong grid
    grid = os.path.join(ROOT, "scenes", "phong-grid.toml")
    if not args.no_povray and shutil.which("povray") and grid in supported:
        pov = os.path.join(work, "phong-grid.pov")
        png = os.path.join(work, "phong-grid--povray.png")
        subprocess.run([sys.executable, os.path.join(ROOT, "tools", "bench", "to_pov.py"), grid,
                        "-o", pov, "--width", str(w), "--height", str(h)], check=True)
        r = subprocess.run(["povray", f"+I{pov}", f"+O{png}", f"+W{w}", f"+H{h}", "+FN", "-D",
                            "-A", "File_Gamma=1.0", "+WT1", "-V"], capture_output=True,
                           text=True)
        if r.returncode == 0 and os.path.exists(png):
            cases.append(dict(scene=grid, kind="povray", mistakes=[], student=png))
        else:
            print("povray failed:\n" + r.stderr[-1500:])
            return 2

    # 2. pairs: of mistakes that each change the scene, sampled deterministically
    pair_futs, pair_list = {}, []
    for s in supported:
        ch = [m for m in single_changed[s] if m != "exponent-wrong:0.5"]
        allpairs = [pr for pr in itertools.combinations(ch, 2)]
        rng = random.Random(names[s])
        chosen = allpairs if args.pairs == 0 or len(allpairs) <= args.pairs else sorted(
            rng.sample(allpairs, args.pairs), key=allpairs.index)
        for pr in chosen:
            sp = shading_part(pr)
            if (s, sp) not in linear and (s, sp) not in pair_futs:
                pair_futs[(s, sp)] = pool.submit(linear_task, s, w, h, sp, npy(s, sp))
            pair_list.append((s, pr))
    for k, f in pair_futs.items():
        linear[k] = np.load(f.result())
    n_pairs_total = len(pair_list)
    for s, pr in pair_list:
        img = encode(s, w, h, pr, linear[(s, shading_part(pr))])
        if not changed(img, imgs[(s, ())]):
            skipped["unchanged_pairs"] += 1
            continue
        if not changed(img, imgs[(s, (pr[0],))]) or not changed(img, imgs[(s, (pr[1],))]):
            skipped["masked_pairs"] += 1  # one of the two hides the other
            continue
        p = os.path.join(work, f"{names[s]}--{pr[0]}+{pr[1]}.ppm")
        imgs[(s, pr)] = img
        wr.write_ppm(p, add_noise(img, names[s] + "+".join(pr)))
        cases.append(dict(scene=s, kind="pair", mistakes=list(pr), student=p))
    pool.shutdown()
    t_render = time.time()

    # 3. grade everything
    with cf.ThreadPoolExecutor(max_workers=args.jobs) as tp:
        gfuts = [tp.submit(grade, illum, c["scene"], c["student"], w, h, has_set, work)
                 for c in cases]
        for c, f in zip(cases, gfuts):
            c["result"], c["seconds"], c["rc"], c["stderr"] = f.result()
    t_grade = time.time()

    # 4. judge
    for c in cases:
        r = c["result"]
        verdict = r.get("verdict") if r else None
        c["verdict"] = verdict
        ds = (r or {}).get("diagnoses", []) or []
        if c["kind"] in ("correct", "correct+noise", "illum", "povray"):
            c["ok"] = verdict == "match"
            continue
        c["detected"] = verdict == "mismatch"
        truth = [base_id(m) for m in c["mistakes"]]
        if c["kind"] == "single":
            c["ok"] = bool(ds) and truth[0] in diag_ids(ds[0])
        else:
            top2 = set().union(*[diag_ids(d) for d in ds[:2]]) if ds else set()
            c["ok"] = all(t in top2 for t in truth)

    def pct(a, b):
        return 100.0 * a / b if b else 100.0

    mis = [c for c in cases if c["kind"] in ("single", "pair")]
    singles = [c for c in cases if c["kind"] == "single"]
    pairs = [c for c in cases if c["kind"] == "pair"]
    correct = [c for c in cases if c["kind"] in ("correct", "correct+noise", "illum", "povray")]
    summary = {
        "size": [w, h],
        "scenes": [names[s] for s in supported],
        "detection": pct(sum(c["detected"] for c in mis), len(mis)),
        "singles_top1": pct(sum(c["ok"] for c in singles), len(singles)),
        "pairs_top2": pct(sum(c["ok"] for c in pairs), len(pairs)),
        "false_positives": sum(not c["ok"] for c in correct),
        "counts": {"singles": len(singles), "pairs": len(pairs), "pairs_rendered": n_pairs_total,
                   "pairs_unchanged": skipped["unchanged_pairs"],
                   "pairs_masked": skipped["masked_pairs"], "correct_images": len(correct),
                   "unchanged_singles": len(skipped["unchanged_singles"])},
        "seconds": {"render": round(t_render - t_start, 1),
                    "grade": round(t_grade - t_render, 1),
                    "grade_mean": round(float(np.mean([c["seconds"] for c in cases])), 2)},
    }

    # --- report ---
    print(f"\nillum grade evaluation at {w}x{h}: {len(supported)} scenes, "
          f"{len(singles)} singles, {len(pairs)} pairs (of {n_pairs_total} rendered: "
          f"{skipped['unchanged_pairs']} unchanged, {skipped['masked_pairs']} with one mistake "
          f"hiding the other), {len(correct)} correct images")
    print(f"\n{'scene':<18} {'unchanged':>9} {'singles':>7} {'det':>5} {'top1':>5} {'pairs':>5} "
          f"{'det':>5} {'top2':>5} {'correct ok':>10}")
    for s in supported:
        cs = [c for c in cases if c["scene"] == s]
        sg = [c for c in cs if c["kind"] == "single"]
        pr = [c for c in cs if c["kind"] == "pair"]
        co = [c for c in cs if c["kind"] in ("correct", "correct+noise", "illum", "povray")]
        nun = sum(u.split(":", 1)[0] == names[s] for u in skipped["unchanged_singles"])
        print(f"{names[s]:<18} {nun:9d} {len(sg):7d} {sum(c['detected'] for c in sg):5d} "
              f"{sum(c['ok'] for c in sg):5d} {len(pr):5d} {sum(c['detected'] for c in pr):5d} "
              f"{sum(c['ok'] for c in pr):5d} {sum(c['ok'] for c in co):>5d}/{len(co)}")
    print(f"\n{'mistake':<30} {'scenes':>6} {'det':>4} {'top1':>4} {'in pairs':>8} {'top2':>4}")
    for m in SINGLES:
        sg = [c for c in singles if c["mistakes"][0] == m]
        pr = [c for c in pairs if m in c["mistakes"]]
        # in a pair, the mistake counts as found when it is in the first two diagnoses
        found = 0
        for c in pr:
            ds = (c["result"] or {}).get("diagnoses", []) or []
            top2 = set().union(*[diag_ids(d) for d in ds[:2]]) if ds else set()
            found += base_id(m) in top2
        print(f"{m:<30} {len(sg):6d} {sum(c['detected'] for c in sg):4d} "
              f"{sum(c['ok'] for c in sg):4d} {len(pr):8d} {found:4d}")

    print("\nfailures (what the grader said: its first diagnoses, confidence):")
    nfail = 0
    order = {"correct": 0, "correct+noise": 0, "illum": 0, "povray": 0, "single": 1, "pair": 2}
    for c in sorted(cases, key=lambda c: order[c["kind"]]):
        if c.get("ok"):
            continue
        nfail += 1
        extra = ""
        ds = (c["result"] or {}).get("diagnoses", []) or []
        if args.explain_failures and c["kind"] in ("single", "pair") and ds:
            # Render the grader's first diagnosis with our renderer: if it is our image of the
            # truth, the scene cannot tell them apart (at the match rule) and the grader's
            # answer is as good as the truth.
            flags = [to_flag(x) for x in ds[0].get("mistakes", [])]
            if flags and None not in flags:
                truth = imgs[(c["scene"], tuple(c["mistakes"]))]
                theirs = wr.render(c["scene"], w, h, mistakes_dict(flags))
                fr, mx = diff_stats(theirs, truth)
                same = "SAME image" if fr <= 0.5 else "differs"
                c["equivalent"] = fr <= 0.5
                extra = f"\n         [{'+'.join(flags)} by our renderer vs the truth: {same}, " \
                        f"{fr:.2f} % px > 2/255, max {mx}]"
        label = "+".join(c["mistakes"]) or c["kind"]
        print(f"  {c['kind']:<6} {names.get(c['scene'], c['scene'])}: {label} -> "
              f"{summarize_diag(c['result'])}{extra}")
        if c["result"] is None:
            print(f"      rc {c['rc']}: {c['stderr'].strip()[:500]}")
    if nfail == 0:
        print("  none")
    factors = []
    for c in singles:
        if base_id(c["mistakes"][0]) == "exponent-wrong" and c["ok"]:
            d0 = c["result"]["diagnoses"][0]
            said = next((m for m in d0.get("mistakes", []) if base_id(m) == "exponent-wrong"), "")
            factors.append(f"{names[c['scene']]} {c['mistakes'][0]} -> {said}")
    eq_s = sum(c.get("equivalent", False) for c in singles if not c["ok"])
    eq_p = sum(c.get("equivalent", False) for c in pairs if not c["ok"])
    summary["singles_top1_or_same_image"] = pct(sum(c["ok"] for c in singles) + eq_s,
                                                len(singles))
    summary["pairs_top2_or_same_image"] = pct(sum(c["ok"] for c in pairs) + eq_p, len(pairs))
    print(f"\nfailed, but the grader's first answer renders the same image as the truth in our "
          f"renderer: {eq_s} singles, {eq_p} pairs (counting them: singles "
          f"{summary['singles_top1_or_same_image']:.1f} %, pairs "
          f"{summary['pairs_top2_or_same_image']:.1f} %)")
    if factors:
        print("\nexponent-wrong, the factor reported (true factor after the colon):")
        for f in factors:
            print("  " + f)
    print("\n(unchanged: catalogue mistakes that change nothing on the scene, not counted; "
          "--json lists them)")

    ok = (summary["detection"] >= THRESHOLDS["detection"] and
          summary["singles_top1"] >= THRESHOLDS["singles_top1"] and
          summary["pairs_top2"] >= THRESHOLDS["pairs_top2"] and summary["false_positives"] == 0)
    summary["passed"] = ok
    print(f"\nsummary: detection {summary['detection']:.1f} % (>= 99), singles top-1 "
          f"{summary['singles_top1']:.1f} % (>= 90), pairs top-2 {summary['pairs_top2']:.1f} % "
          f"(>= 70), correct images flagged {summary['false_positives']} (= 0): "
          f"{'PASS' if ok else 'FAIL'}; render {summary['seconds']['render']} s, grade "
          f"{summary['seconds']['grade']} s ({summary['seconds']['grade_mean']} s each)")
    if args.json_out:
        out = dict(summary=summary, unchanged=skipped["unchanged_singles"], cases=[
            {k: v for k, v in c.items() if k not in ("stderr",)} for c in cases])
        for c in out["cases"]:
            c["scene"] = os.path.relpath(c["scene"], ROOT)
            c["student"] = os.path.basename(c["student"])
        with open(args.json_out, "w") as fh:
            json.dump(out, fh, indent=1)
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
