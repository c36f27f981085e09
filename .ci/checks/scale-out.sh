#!/usr/bin/env bash
# The scale-out examples (docs/scale-out.md, examples/scale-out/) that need no scheduler, run
# for real on this machine and compared byte for byte with one full render:
#   1. parallel-regions.sh: a 4 × 3 grid of regions with GNU parallel, or xargs -P without it;
#   2. k8s-indexed-job.yaml: the container's command, read from the YAML, for every completion
#      index (and the merge job's), with the paths of the image pointed at this checkout.
# The Slurm examples run on a real one-node cluster in slurm.sh.
# Needs bash, coreutils and the workspace; python3 with PyYAML for step 2 (skipped without).
# Installs nothing.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
CHECK=scale-out
# shellcheck source=../lib.sh
. .ci/lib.sh
cargo build -q -p illum-cli
illum=$(cargo_target_dir)/debug/illum
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
same() { cmp "$1" "$2" && echo "scale-out: $3: identical to the full render"; }

# 1. GNU parallel / xargs -P on one machine.
ILLUM=$illum JOBS=2 bash examples/scale-out/parallel-regions.sh scenes/colored.toml \
  "$work/parallel.png" 160 90 4 3 -- --set shading.ambient=0.2
"$illum" render -q scenes/colored.toml --width 160 --height 90 --set shading.ambient=0.2 \
  -o "$work/full.png"
same "$work/parallel.png" "$work/full.png" "parallel-regions.sh (4×3 regions, merged)"

# 2. The Kubernetes Indexed Job's command, index by index.
if python3 -c 'import yaml' 2>/dev/null; then
  mkdir -p "$work/bin" "$work/k8s"
  ln -s "$illum" "$work/bin/illum"
  ln -s "$root/examples/scale-out/tile.sh" "$work/bin/illum-tile"
  chmod +x examples/scale-out/tile.sh
  python3 - "$root" "$work" <<'PY'
import os, subprocess, sys, yaml
root, work = sys.argv[1], sys.argv[2]
def container(path, kind="Job"):
    docs = [d for d in yaml.safe_load_all(open(path)) if d and d["kind"] == kind]
    assert len(docs) == 1, path
    job = docs[0]
    return job, job["spec"]["template"]["spec"]["containers"][0]
job, c = container(f"{root}/examples/scale-out/k8s-indexed-job.yaml")
assert job["spec"]["completionMode"] == "Indexed"
n = job["spec"]["completions"]
env = {e["name"]: e["value"] for e in c["env"]}
assert int(env["COLS"]) * int(env["ROWS"]) == n, "completions must be COLS × ROWS"
# The image's paths, pointed at this checkout; a small picture.
env.update(SCENE=f"{root}/scenes/attenuation.toml", WIDTH="96", HEIGHT="64",
           PARTS=f"{work}/k8s/poster.parts")
base = dict(os.environ, PATH=f"{work}/bin:" + os.environ["PATH"], **env)
for i in range(n):
    subprocess.run(c["command"], env=dict(base, JOB_COMPLETION_INDEX=str(i)), check=True,
                   stderr=subprocess.DEVNULL)
_, m = container(f"{root}/examples/scale-out/k8s-merge-job.yaml")
cmd = [a.replace("/out/", f"{work}/k8s/") for a in m["command"]]
subprocess.run(cmd, env=dict(base, PARTS=f"{work}/k8s/poster.parts"), check=True)
print(f"scale-out: k8s-indexed-job.yaml: {n} indices rendered and merged")
PY
  "$illum" render -q scenes/attenuation.toml --width 96 --height 64 -o "$work/k8s-full.png"
  same "$work/k8s/poster.png" "$work/k8s-full.png" "k8s-indexed-job.yaml + k8s-merge-job.yaml"
else
  echo "scale-out: python3 with PyYAML not found: skipping the Kubernetes check"
fi
