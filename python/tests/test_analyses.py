"""sweep, linearize, stiffness and compare against the command line's files and reports."""
import csv
import json

import numpy as np
import pytest

import blocksim
from conftest import FIG5, SOURCE, cli

FIG7 = SOURCE / "diagrams" / "fig7_mismatch_estimator49.json"
METRICS = {"e_max": {"kind": "max_abs", "signal": "tracking_error.y", "window": [0.5, 1]}}


def drop_wall(o):
    if isinstance(o, dict):
        return {k: drop_wall(v) for k, v in o.items() if k != "wall_time_s"}
    if isinstance(o, list):
        return [drop_wall(v) for v in o]
    return o


def test_sweep_equals_the_clis_summary_csv(exe, tmp_path):
    spec = {"blocksim_sweep": 1, "grid": {"controller.L": [35, 70, 140]}, "set": {"simulation.t_final": 1},
            "metrics": METRICS}
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    cli(exe, "sweep", FIG7, "--spec", tmp_path / "spec.json", "--out", tmp_path / "cli", "-q", "--jobs", "2")
    df = blocksim.sweep(FIG7, grid=spec["grid"], set=spec["set"], metrics=METRICS, jobs=2, out=tmp_path / "py")
    cli_csv = (tmp_path / "cli" / "summary.csv").read_bytes()
    assert cli_csv == (tmp_path / "py" / "summary.csv").read_bytes()
    rows = list(csv.reader(cli_csv.decode().splitlines()))
    assert list(df.columns) == rows[0]
    assert len(df) == len(rows) - 1 == 3
    for name in rows[0]:
        col = [r[rows[0].index(name)] for r in rows[1:]]
        if name == "failure":
            assert list(df[name]) == col
        else:
            assert [float(v) for v in df[name]] == [float(v) for v in col], name
    assert df.attrs["sweep"]["failed"] == 0
    # Without out=, the same rows from a temporary folder that is gone afterwards.
    df2 = blocksim.sweep(blocksim.load(FIG7), grid=spec["grid"], set=spec["set"], metrics=METRICS, jobs=1)
    assert df2.equals(df)


def test_a_text_axis_is_a_column_of_strings(tmp_path):
    # The solver as an axis: pandas reads its texts as strings, and each run used its own
    # solver (BDF and Adams take different numbers of steps on this stiff loop).
    df = blocksim.sweep(FIG7, grid={"simulation.solver": ["bdf", "adams"]}, set={"simulation.t_final": 0.2},
                        metrics=METRICS, jobs=1)
    assert list(df["simulation.solver"]) == ["bdf", "adams"]
    assert df["simulation.solver"].dtype == object
    assert df["steps"][0] != df["steps"][1] and list(df["success"]) == [1, 1]


def test_sweep_of_a_text_diagram_is_refused():
    with pytest.raises(ValueError, match="loaded from text"):
        blocksim.sweep(blocksim.loads(FIG5.read_text(), name=str(FIG5)), grid={"controller.L": [1, 2]})


def test_linearize_equals_the_clis_linearization_json(exe, tmp_path):
    cli(exe, "linearize", FIG5, "--at", "1", "--inputs", "disturbance.y", "--outputs", "tracking_error.y",
        "--out", tmp_path / "lin", "--format", "json")
    ref = json.loads((tmp_path / "lin" / "linearization.json").read_text())
    m = blocksim.load(FIG5).linearize(t=1, inputs=["disturbance.y"], outputs=["tracking_error.y"])
    assert m.json == ref
    for k in "ABCD":
        assert np.array_equal(getattr(m, k), np.array(ref[k], dtype=float).reshape(getattr(m, k).shape)), k
    assert m.states == ref["states"] and m.inputs == ["disturbance.y[0]", "disturbance.y[1]"]
    ss = m.to_scipy()
    assert np.array_equal(ss.A, m.A)
    with pytest.raises(blocksim.DiagramError, match="t=: 9 is outside"):
        blocksim.load(FIG5).linearize(t=9)


def test_stiffness_equals_the_clis_report(exe):
    ref = json.loads(cli(exe, "stiffness", FIG5, "--json", "--times", "0.5", "1", "--t-final", "1").stdout)
    assert blocksim.load(FIG5).stiffness(times=[0.5, 1], t_final=1) == ref


def test_compare_equals_the_clis_report(exe, tmp_path):
    cli(exe, "compare", FIG5, "--solvers", "bdf:rtol=1e-6", "rk4:dt=1e-4", "--t-final", "0.2", "--out",
        tmp_path / "c", "--no-plots")
    ref = json.loads((tmp_path / "c" / "compare.json").read_text())
    got = blocksim.load(FIG5).compare(["bdf:rtol=1e-6", "rk4:dt=1e-4"], t_final=0.2)
    assert drop_wall(got) == drop_wall(ref)
    assert [c["config"] for c in got["configs"]] == ["bdf:rtol=1e-6", "rk4:dt=1e-4"]
