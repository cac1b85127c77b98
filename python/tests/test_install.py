"""cmake --install puts a package python3 imports, linked to the installed library."""
import os
import pathlib
import subprocess
import sys

import pytest

from conftest import FIG5


def test_the_installed_package_imports_and_runs(tmp_path):
    build, where = os.environ.get("BLOCKSIM_BINARY_DIR"), os.environ.get("BLOCKSIM_PYTHON_INSTALL_DIR")
    if not build or not where:
        pytest.skip("run through ctest (BLOCKSIM_BINARY_DIR, BLOCKSIM_PYTHON_INSTALL_DIR)")
    prefix = tmp_path / "prefix"
    p = subprocess.run(["cmake", "--install", build, "--prefix", str(prefix)], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    site = prefix / where
    assert (site / "blocksim" / "__init__.py").exists()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(site)
    code = ("import blocksim, sys; r = blocksim.load(sys.argv[1]).run(t_final=0.01); "
            "print(blocksim.__file__); print(blocksim._core.__file__); print(r.complete)")
    p = subprocess.run([sys.executable, "-c", code, str(FIG5)], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.split()
    assert all(pathlib.Path(f).resolve().is_relative_to(prefix.resolve()) for f in lines[:2]), lines
    assert lines[2] == "True"
    # The module finds the installed libblocksim (its RPATH), not the build tree's.
    ldd = subprocess.run(["ldd", lines[1]], capture_output=True, text=True).stdout
    lib = [l for l in ldd.splitlines() if "libblocksim" in l]
    assert lib and str(prefix.resolve()) in lib[0], ldd
