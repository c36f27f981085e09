"""Shared fixtures: the repository's root and the `illum` command-line binary to compare with.

The binary is $ILLUM (what .ci/checks/python.sh sets), else `release/illum` in the folder cargo
reports as its target directory.
"""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def _cli() -> pathlib.Path:
    given = os.environ.get("ILLUM")
    if given:
        return pathlib.Path(given)
    meta = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    )
    return pathlib.Path(json.loads(meta.stdout)["target_directory"]) / "release" / "illum"


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    """The repository's root."""
    return ROOT


@pytest.fixture(scope="session")
def cli():
    """Run the `illum` binary: cli(*args) -> CompletedProcess (text, not checked)."""
    path = _cli()
    if not path.exists():
        pytest.fail(f"no illum binary at {path}: build it with cargo build --release --bin illum "
                    "or set ILLUM")

    def run(*args, **kw):
        return subprocess.run([str(path), *map(str, args)], capture_output=True, text=True,
                              cwd=kw.pop("cwd", ROOT), **kw)

    run.path = path
    return run
