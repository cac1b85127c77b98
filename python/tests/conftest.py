"""Shared fixtures: the source tree, the command-line program the package is compared with."""
import os
import pathlib
import subprocess

import pytest

SOURCE = pathlib.Path(os.environ.get("BLOCKSIM_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
FIG5 = SOURCE / "diagrams" / "fig5_nmpc_estimator49.json"


@pytest.fixture(scope="session")
def exe():
    path = os.environ.get("BLOCKSIM_EXE")
    if not path:
        pytest.skip("BLOCKSIM_EXE (the blocksim program) is not set; run through ctest")
    return path


def cli(exe, *args, check=True):
    p = subprocess.run([exe, *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError("blocksim %s failed (%d): %s" % (" ".join(map(str, args)), p.returncode, p.stderr))
    return p
