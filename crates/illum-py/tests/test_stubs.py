"""The type stubs say what the extension has (mypy's stubtest), and the package type-checks."""

import os
import pathlib
import shutil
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
    # The installed package's sources and stubs, checked as a folder of their own: mypy given
    # a folder inside site-packages takes site-packages for a source root, whose modules then
    # shadow the libraries'.
    package = pathlib.Path(illum.__file__).parent
    shutil.copytree(package, tmp_path / "illum", ignore=shutil.ignore_patterns("*.so", "*.pyd"))
    out = run(tmp_path, "mypy", "--ignore-missing-imports", "illum")
    assert out.returncode == 0, out.stdout + out.stderr
