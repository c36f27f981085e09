#!/usr/bin/env bash
# The Python package (crates/illum-py): in a fresh virtualenv under the cargo target dir,
# `maturin build` makes the wheel (abi3, CPython ≥ 3.9), pip installs it, and pytest runs
# crates/illum-py/tests: the lecture's hand values (the README's pixel (480, 270) = 0.487281,
# N·L and R·V), renders whose PNG bytes are `illum render`'s, `shade` over arrays against the
# formula point by point and the library's one-point `shade`, errors with file:line:col,
# passes that sum to the beauty, Ctrl-C raising KeyboardInterrupt, the widgets, the docstring
# examples, and examples/lecture.ipynb executed with nbclient and ipykernel. Then the README's
# install step, `pip install ./crates/illum-py`, in the same virtualenv (the cargo build is
# the same, so it is cached).
#
# The extension is built outside the workspace (the root Cargo.toml excludes it), so
# `cargo test --workspace` never needs Python; its `cargo fmt --check` and `cargo clippy -D
# warnings` are run here. Installs python3-venv with apt-get when venv is
# missing (as root, or with sudo -n); pip takes the tools in crates/illum-py/requirements-test.txt
# from PyPI. Works from a clean clone, with CI=true and no stdin.
# Environment: PYTHON (default python3), KEEP=1 keeps the virtualenv and the wheel.
set -euo pipefail
cd "$(dirname "$0")/../.."
exec </dev/null
export DEBIAN_FRONTEND=noninteractive PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_INPUT=1 \
  PIP_PROGRESS_BAR=off

CHECK=python
# shellcheck source=../lib.sh
. .ci/lib.sh

start=$(date +%s)
lap() { echo "python: $1 at $(($(date +%s) - start)) s"; }
target=$(cargo_target_dir)
work="$target/python-check"
rm -rf "$work"
mkdir -p "$work"
if [ "${KEEP:-}" != 1 ]; then trap 'rm -rf "$work"' EXIT; fi
# Bytecode is compiled when a module is first imported, not for every file pip installs (a
# third of the install's time), and kept under the work folder, out of the repository.
export PYTHONPYCACHEPREFIX="$work/pycache"

python=${PYTHON:-python3}
if ! "$python" -m venv "$work/venv" >/dev/null 2>&1; then
  echo "python: installing python3-venv"
  apt_install python3-venv
  rm -rf "$work/venv"
  "$python" -m venv "$work/venv"
fi
py="$work/venv/bin/python"
"$py" --version
"$py" -m pip install -q --no-compile -r crates/illum-py/requirements-test.txt
lap "test tools installed"

export CARGO_TARGET_DIR="$target"
# The crate is outside the workspace, so .ci/run's fmt and clippy steps do not see it.
cargo fmt --manifest-path crates/illum-py/Cargo.toml -- --check
"$work/venv/bin/maturin" build --release -m crates/illum-py/Cargo.toml -i "$py" \
  -o "$work/wheels" 2>&1 | grep -v '^ *Compiling ' || true
wheel=$(find "$work/wheels" -name 'illum-*-cp39-abi3-*.whl' | head -n 1)
[ -n "$wheel" ] || { echo "python: no abi3 wheel in $work/wheels" >&2; ls "$work/wheels" >&2; exit 1; }
echo "python: built $(basename "$wheel")"
"$py" -m pip install -q "$wheel"
lap "wheel built and installed"
# Clippy after the build, seeing the interpreter configuration maturin wrote (abi3: the same
# for every CPython): pyo3's build scripts re-run when PYO3_CONFIG_FILE changes, and a clippy
# without it would make the next build compile pyo3, numpy and the extension again.
config=$(ls -t "$target"/maturin/pyo3-config-*.txt | head -n 1)
PYO3_CONFIG_FILE="$config" cargo clippy --quiet --manifest-path crates/illum-py/Cargo.toml \
  --release --all-targets -- -D warnings
lap "clippy done"

cargo build --release --quiet --bin illum
ILLUM="$target/release/illum" "$py" -m pytest crates/illum-py/tests -q -p no:cacheprovider
lap "pytest done"

# The README's step: pip builds the package from its folder (maturin's build backend).
"$py" -m pip install -q --force-reinstall --no-deps ./crates/illum-py
"$py" -c 'import illum; i = illum.render(illum.Scene.phong_grid()); assert abs(float(i[270, 480, 0]) - 0.487281) < 1e-6'
lap "pip install ./crates/illum-py done"
if [ "${KEEP:-}" != 1 ]; then rm -rf "$work"; fi
echo "python: ok in $(($(date +%s) - start)) s"
