"""lookup_2d against scipy's RegularGridInterpolator, on every row of a run."""
import json

import numpy as np
import pytest
import scipy.interpolate

import blocksim

X = [-2.0, -0.5, 0.0, 1.5]
Y = [-1.0, 0.2, 1.0]
Z = [[1.0, -1.0, 0.5], [2.0, 0.0, -0.5], [0.3, 1.2, 2.5], [-1.0, 0.7, 0.1]]


def diagram(params, t_final=9.0):
    """u1 sweeps [-3, 3] and u2 [-2, 2] at other frequencies: both leave the grid."""
    return {"name": "lut2", "blocks": [
        {"name": "a", "type": "sine", "params": {"amplitude": 3.0, "omega": 1.0}},
        {"name": "b", "type": "sine", "params": {"amplitude": 2.0, "omega": 1.7, "phase": 0.4}},
        {"name": "lut", "type": "lookup_2d", "params": params}],
        "connections": [{"from": "a.y", "to": "lut.u1"}, {"from": "b.y", "to": "lut.u2"}],
        "log": ["a.y", "b.y", "lut.y"],
        "simulation": {"t_final": t_final, "rtol": 1e-10, "atol": 1e-12, "max_step": 0.05,
                       "output_interval": 0.01}}


def run(params):
    r = blocksim.loads(json.dumps(diagram(params))).run()
    assert r.complete, r.reason
    return r["a.y"], r["b.y"], r["lut.y"]


def passes(u, levels):
    return sum(int(np.sum((u[1:] - x) * (u[:-1] - x) < 0)) for x in levels)


@pytest.mark.parametrize("events", [True, False])
def test_bilinear_is_scipys_regular_grid_interpolator(events):
    u1, u2, y = run({"x": X, "y": Y, "z": Z, "breakpoint_events": events})
    f = scipy.interpolate.RegularGridInterpolator((X, Y), np.array(Z), method="linear")
    expected = f(np.column_stack([np.clip(u1, X[0], X[-1]), np.clip(u2, Y[0], Y[-1])]))
    assert np.max(np.abs(y - expected)) < 1e-11


def test_every_grid_line_passed_is_an_event():
    r = blocksim.loads(json.dumps(diagram({"x": X, "y": Y, "z": Z}))).run()
    assert r.complete, r.reason
    rows = r.event == 0
    u1, u2 = r["a.y"][rows], r["b.y"][rows]
    assert r.stats["events"]["state_events"] == passes(u1, X) + passes(u2, Y)


def test_linear_extrapolation_continues_the_edge_cells():
    u1, u2, y = run({"x": X, "y": Y, "z": Z, "extrapolation": "linear"})
    f = scipy.interpolate.RegularGridInterpolator((X, Y), np.array(Z), method="linear", bounds_error=False,
                                                  fill_value=None)
    assert np.max(np.abs(u1)) > 2.9 and np.max(np.abs(u2)) > 1.9  # the run does leave the grid
    assert np.max(np.abs(y - f(np.column_stack([u1, u2])))) < 1e-10


def test_error_extrapolation_names_the_input():
    r = blocksim.loads(json.dumps(diagram({"x": X, "y": Y, "z": Z, "extrapolation": "error"}))).run()
    assert not r.complete
    # u2 = 2 sin(1.7 t + 0.4) leaves [-1, 1] first, at t = (asin(1/2) - 0.4) / 1.7
    assert "lookup_2d: input u2 = " in r.reason and "is outside the table [-1, 1]" in r.reason, r.reason
    assert r.t[-1] <= (np.arcsin(0.5) - 0.4) / 1.7 + 1e-9


def test_a_grid_from_csv_is_the_inline_grid(tmp_path):
    lines = ["u1 \\ u2," + ",".join(repr(v) for v in Y)]
    lines += [repr(x) + "," + ",".join(repr(v) for v in row) for x, row in zip(X, Z)]
    (tmp_path / "map.csv").write_text("# a map\n" + "\n".join(lines) + "\n")
    d = diagram({"table": {"type": "csv", "file": "map.csv"}})
    (tmp_path / "d.json").write_text(json.dumps(d))
    r = blocksim.load(tmp_path / "d.json").run()
    assert r.complete, r.reason
    _, _, inline = run({"x": X, "y": Y, "z": Z})
    assert np.array_equal(r["lut.y"], inline)


@pytest.mark.parametrize("params,message", [
    ({"x": X, "y": Y, "z": Z[:3]}, "is 3 x 3, the grid is 4 x 3"),
    ({"x": [0.0, 1.0, 1.0, 2.0], "y": Y, "z": Z}, "must increase strictly: [1] = 1, [2] = 1"),
    ({"x": X, "y": [0.0], "z": [[1.0]] * 4}, "needs at least 2 breakpoints, got 1"),
    ({"x": X, "z": Z}, "must be given (or a table)"),
])
def test_bad_grids_are_named(params, message):
    with pytest.raises(blocksim.DiagramError) as e:
        blocksim.loads(json.dumps(diagram(params)))
    where, text = e.value.problems[0]
    assert where.startswith("/blocks/2/params/"), e.value.problems
    assert message in text, text


@pytest.mark.parametrize("csv,message", [
    ("c,0,1\n0,1,2\n", "a grid needs a row of y breakpoints and 2 rows"),
    ("c,0,1\n0,1,2\n1,2,z\n", 'map.csv:3:3: "z" is not a finite number'),
    ("c,1,0\n0,1,2\n1,2,3\n", "y must increase strictly: [0] = 1, [1] = 0"),
])
def test_bad_csv_grids_are_named(tmp_path, csv, message):
    (tmp_path / "map.csv").write_text(csv)
    (tmp_path / "d.json").write_text(json.dumps(diagram({"table": {"type": "csv", "file": "map.csv"}})))
    with pytest.raises(blocksim.DiagramError) as e:
        blocksim.load(tmp_path / "d.json")
    where, text = e.value.problems[0]
    assert where == "/blocks/2/params/table/file" or where == "/blocks/2/params/table", e.value.problems
    assert message in text, text
