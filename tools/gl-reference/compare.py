#!/usr/bin/env python3
"""Compare two lighting output files (gl_reference.py / spec_model.py / illum shade).

    python compare.py A.json B.json [--tol 5e-5] [--top N]
                      [--cases cases.json --skip-deviations]

Per channel of "lit" and "color" it takes |A - B|, prints the maximum for each
of the two and the worst case/vertex/channel, and exits 1 if a maximum is above
--tol, or if any value is null (NaN/Inf written as null counts as an infinite
difference); 2 if the files do not line up (different case counts, names or
vertex counts, or a value that is not a list of 4 numbers).

With --cases and --skip-deviations, vertices that sit on a documented Mesa
deviation (mesa_deviations.py, DEVIATIONS.md) are left out and counted; use it
to compare Mesa with spec_model.py on raw (gen_cases.py --raw) cases.
"""

import argparse
import json
import math
import sys


def load(path):
    with open(path) as fh:
        doc = json.load(fh)
    if not isinstance(doc, dict) or not isinstance(doc.get("cases"), list):
        raise ValueError("%s: not an output file ({\"cases\": [...]})" % path)
    return doc["cases"]


def main():
    ap = argparse.ArgumentParser(description="compare two lighting output files")
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--tol", type=float, default=5e-5)
    ap.add_argument("--top", type=int, default=1, help="print the N worst vertices")
    ap.add_argument("--keys", default="lit,color",
                    help="which colours to compare (default lit,color; shader_check.py's "
                         "output has only color)")
    ap.add_argument("--cases", help="the cases file both outputs were made from")
    ap.add_argument("--skip-deviations", action="store_true",
                    help="with --cases: leave out vertices on documented Mesa deviations")
    args = ap.parse_args()
    skip = None
    if args.skip_deviations:
        if not args.cases:
            ap.error("--skip-deviations needs --cases")
        import caseio
        import mesa_deviations
        skip = {}
        for ci, case in enumerate(caseio.load_cases(args.cases)):
            for vi, v in enumerate(case["vertices"]):
                h = mesa_deviations.hits(case, v)
                if h:
                    skip[(ci, vi)] = h

    try:
        A, B = load(args.a), load(args.b)
    except (OSError, ValueError) as e:
        print("error: %s" % e, file=sys.stderr)
        return 2
    if len(A) != len(B):
        print("error: %d cases in %s but %d in %s" % (len(A), args.a, len(B), args.b),
              file=sys.stderr)
        return 2
    keys = [k for k in args.keys.split(",") if k]
    worst = {k: [] for k in keys}  # (diff, case index, vertex index, channel)
    bad = 0
    nverts = 0
    marked = {}
    for ci, (ca, cb) in enumerate(zip(A, B)):
        if ca.get("name") != cb.get("name"):
            print("error: case %d is %r in A but %r in B" % (ci, ca.get("name"), cb.get("name")),
                  file=sys.stderr)
            return 2
        va, vb = ca.get("vertices", []), cb.get("vertices", [])
        if len(va) != len(vb):
            print("error: case %d (%s): %d vertices in A, %d in B"
                  % (ci, ca.get("name"), len(va), len(vb)), file=sys.stderr)
            return 2
        for vi, (xa, xb) in enumerate(zip(va, vb)):
            if skip is not None and (ci, vi) in skip:
                continue
            if "skip" in xa or "skip" in xb:
                # shader_check.py --per-fragment: a vertex on a step of the equation
                marked[xa.get("skip") or xb.get("skip")] = marked.get(
                    xa.get("skip") or xb.get("skip"), 0) + 1
                continue
            nverts += 1
            for key in keys:
                pa, pb = xa.get(key), xb.get(key)
                if not (isinstance(pa, list) and isinstance(pb, list)
                        and len(pa) == 4 and len(pb) == 4):
                    print("error: case %d (%s) vertex %d: %s is not 4 numbers"
                          % (ci, ca.get("name"), vi, key), file=sys.stderr)
                    return 2
                for ch in range(4):
                    a, b = pa[ch], pb[ch]
                    if not isinstance(a, (int, float)) or not isinstance(b, (int, float)):
                        d = math.inf  # null (NaN/Inf written as null) never matches
                        bad += 1
                    else:
                        d = abs(float(a) - float(b))
                    worst[key].append((d, ci, vi, ch))
    status = 0
    for key in keys:
        lst = sorted(worst[key], key=lambda t: -t[0])[:max(args.top, 1)]
        if not lst:
            print("%-5s no vertices compared" % key)
            continue
        for rank, (d, ci, vi, ch) in enumerate(lst):
            head = ("%-5s max |A-B| = %.3g" % (key, d)) if rank == 0 else "      %.3g" % d
            print("%s  at case %d %s, vertex %d, channel %s\n        A=%s\n        B=%s"
                  % (head, ci, json.dumps(A[ci].get("name")), vi, "rgba"[ch],
                     A[ci]["vertices"][vi][key], B[ci]["vertices"][vi][key]))
        if not lst[0][0] <= args.tol:
            status = 1
    print("%d cases, %d vertices, tolerance %g: %s"
          % (len(A), nverts, args.tol, "FAIL" if status else "ok"))
    if skip:
        from collections import Counter
        cnt = Counter(i for h in skip.values() for i in h)
        print("skipped %d vertices on documented deviations: %s"
              % (len(skip), ", ".join("%s %d" % kv for kv in sorted(cnt.items()))))
    if marked:
        print("skipped vertices marked by the output: %s"
              % ", ".join("%s %d" % kv for kv in sorted(marked.items())))
    if bad:
        print("%d channel(s) were null (NaN or infinity)" % bad)
    return status


if __name__ == "__main__":
    sys.exit(main())
