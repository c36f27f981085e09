"""The type stubs say what the extension has (mypy's stubtest), and the package type-checks."""

import os
import pathlib
import subprocess
import sys

import illum


def run(tmp_path, *args):
    env = dict(os.environ, MYPY_CACHE_DIR=str(tmp_path / "mypy-cache"))
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True,
                          cwd=tmp_path, env=env)


def test_the_stubs_match_the_extension(tmp_path):
    out = run(tmp_path, "mypy.stubtest", "illum._illum")
    assert out.returncode == 0, out.stdout + out.stderr


def test_the_package_type_checks(tmp_path):
    package = pathlib.Path(illum.__file__).parent
    out = run(tmp_path, "mypy", "--ignore-missing-imports", str(package))
    assert out.returncode == 0, out.stdout + out.stderr
