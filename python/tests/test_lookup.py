"""lookup_1d against numpy.interp and scipy's PchipInterpolator, on every row of a run."""
import json

import numpy as np
import pytest
import scipy.interpolate

import blocksim

X = [-2.0, -1.0, 0.0, 0.5, 2.0]
Y = [1.0, -1.0, 0.5, 2.0, 1.5]


def run(params, t_final=7.0, events=True):
    p = dict(params, x=X, y=Y, breakpoint_events=events)
    d = {"name": "lut", "blocks": [{"name": "src", "type": "sine", "params": {"amplitude": 3.0}},
                                   {"name": "lut", "type": "lookup_1d", "params": p}],
         "connections": [{"from": "src.y", "to": "lut.u"}], "log": ["src.y", "lut.y"],
         "simulation": {"t_final": t_final, "rtol": 1e-10, "atol": 1e-12, "max_step": 0.05,
                        "output_interval": 0.01}}
    return blocksim.loads(json.dumps(d)).run()


def passes(u, levels=X):
    """How many times u passes a breakpoint (strict sign changes between rows; u starts on
    the breakpoint 0, which is no pass)."""
    return sum(int(np.sum((u[1:] - x) * (u[:-1] - x) < 0)) for x in levels)


@pytest.mark.parametrize("events", [True, False])
def test_linear_is_numpy_interp(events):
    r = run({"interpolation": "linear", "extrapolation": "clip"}, events=events)
    assert r.complete, r.reason
    u, y = r["src.y"], r["lut.y"]
    assert np.max(np.abs(y - np.interp(u, X, Y))) < 1e-11
    if events:  # every pass of a breakpoint located as an event (u spans [-3, 3])
        assert r.stats["events"]["state_events"] == passes(u[r.event == 0])


def test_linear_extrapolation_is_the_end_segments_line():
    r = run({"interpolation": "linear", "extrapolation": "linear"})
    u, y = r["src.y"], r["lut.y"]
    f = scipy.interpolate.interp1d(X, Y, kind="linear", fill_value="extrapolate")
    assert np.max(np.abs(y - f(u))) < 1e-11


@pytest.mark.parametrize("extrapolation", ["clip", "linear"])
def test_pchip_is_scipys(extrapolation):
    r = run({"interpolation": "pchip", "extrapolation": extrapolation})
    assert r.complete, r.reason
    u, y = r["src.y"], r["lut.y"]
    p = scipy.interpolate.PchipInterpolator(X, Y)
    inside = (u >= X[0]) & (u <= X[-1])
    assert inside.sum() > 100 and (~inside).sum() > 100
    assert np.max(np.abs(y[inside] - p(u[inside]))) < 1e-11
    if extrapolation == "clip":
        expected = np.where(u < X[0], Y[0], Y[-1])
    else:  # the tangent at the end
        d = p.derivative()
        expected = np.where(u < X[0], Y[0] + d(X[0]) * (u - X[0]), Y[-1] + d(X[-1]) * (u - X[-1]))
    assert np.max(np.abs(y[~inside] - expected[~inside])) < 1e-11


def test_nearest_takes_the_nearer_breakpoint():
    r = run({"interpolation": "nearest"})
    # The row just before an event is the left limit: the value of the piece u leaves.
    keep = r.event != 1
    u, y = r["src.y"][keep], r["lut.y"][keep]
    x = np.array(X)
    k = np.clip(np.searchsorted((x[1:] + x[:-1]) / 2, u, side="right"), 0, len(X) - 1)
    assert np.array_equal(y, np.array(Y)[k])
    assert r.stats["events"]["state_events"] == passes(r["src.y"][r.event == 0], (x[1:] + x[:-1]) / 2) + \
        passes(r["src.y"][r.event == 0], [X[0], X[-1]])


def test_extrapolation_error_ends_the_run_and_keeps_the_rows():
    r = run({"extrapolation": "error"})
    assert not r.complete
    assert "outside the table [-2, 2]" in r.reason, r.reason
    assert len(r.t) > 10 and abs(r["src.y"][-1]) <= 2.0 + 1e-6


def test_bad_tables_are_named_at_their_paths():
    d = {"name": "lut", "blocks": [{"name": "l", "type": "lookup_1d", "params": {"x": [0, 2, 1], "y": [1, 2, 3]}}],
         "connections": []}
    with pytest.raises(blocksim.DiagramError) as e:
        blocksim.loads(json.dumps(d))
    assert e.value.problems[0][0] == "/blocks/0/params/x" and "increase strictly" in e.value.problems[0][1]
    d["blocks"][0]["params"] = {"x": [0, 1], "y": [1, 2, 3]}
    with pytest.raises(blocksim.DiagramError) as e:
        blocksim.loads(json.dumps(d))
    assert e.value.problems[0][0] == "/blocks/0/params/y"


@pytest.mark.parametrize("points", [2, 3, 5, 9])
def test_spline_is_scipys_cubic_spline(points):
    xs = np.linspace(-2.5, 2.5, points) + 0.1 * np.sin(np.arange(points))  # uneven spacing
    ys = np.cos(xs) + 0.3 * xs
    d = {"name": "lut", "blocks": [{"name": "src", "type": "sine", "params": {"amplitude": 3.0}},
                                   {"name": "lut", "type": "lookup_1d",
                                    "params": {"x": list(xs), "y": list(ys), "interpolation": "spline",
                                               "extrapolation": "linear"}}],
         "connections": [{"from": "src.y", "to": "lut.u"}], "log": ["src.y", "lut.y"],
         "simulation": {"t_final": 7.0, "rtol": 1e-10, "atol": 1e-12, "max_step": 0.05, "output_interval": 0.01}}
    r = blocksim.loads(json.dumps(d)).run()
    assert r.complete, r.reason
    u, y = r["src.y"], r["lut.y"]
    c = scipy.interpolate.CubicSpline(xs, ys)  # not-a-knot, as the block's
    inside = (u >= xs[0]) & (u <= xs[-1])
    assert np.max(np.abs(y[inside] - c(u[inside]))) < 1e-10
    dc = c.derivative()
    expected = np.where(u < xs[0], ys[0] + dc(xs[0]) * (u - xs[0]), ys[-1] + dc(xs[-1]) * (u - xs[-1]))
    assert np.max(np.abs(y[~inside] - expected[~inside])) < 1e-10


def table_diagram(tmp_path, csv_text, table=None, **params):
    (tmp_path / "motor.csv").write_text(csv_text)
    p = dict(params, table=dict({"type": "csv", "file": "motor.csv", "x": "speed", "y": "torque"}, **(table or {})))
    d = {"name": "lut", "blocks": [{"name": "src", "type": "sine", "params": {"amplitude": 3.0}},
                                   {"name": "lut", "type": "lookup_1d", "params": p}],
         "connections": [{"from": "src.y", "to": "lut.u"}], "log": ["src.y", "lut.y"],
         "simulation": {"t_final": 7.0, "rtol": 1e-10, "atol": 1e-12, "max_step": 0.05, "output_interval": 0.01}}
    (tmp_path / "d.json").write_text(json.dumps(d))
    return tmp_path / "d.json"


def test_a_table_from_csv_is_the_inline_table(tmp_path):
    csv = "# a motor's torque curve\nspeed, torque,\"note, quoted\"\n" + "".join(
        f"{x!r},{y!r},a\n" for x, y in zip(X, Y)) + "\n"
    r = blocksim.load(table_diagram(tmp_path, csv, interpolation="pchip")).run()
    assert r.complete, r.reason
    u, y = r["src.y"], r["lut.y"]
    assert np.max(np.abs(y - scipy.interpolate.PchipInterpolator(X, Y, extrapolate=False)(np.clip(u, X[0], X[-1])))) \
        < 1e-11
    # The run lists the table among its sources, with its digest.
    src = [s for s in r.stats["sources"] if s["role"] == "data"]
    assert len(src) == 1 and src[0]["path"] == str(tmp_path / "motor.csv") and len(src[0]["sha256"]) == 64


@pytest.mark.parametrize("csv,table,params,message", [
    ("speed,torque\n0,1\n1,x2\n", {}, {}, 'motor.csv:3:2: "x2" is not a finite number (column "torque")'),
    ("speed,torque\n0,1\n1\n", {}, {}, "motor.csv:3: 1 cells, the first row has 2"),
    ("speed,torque\n0,1\n1,2\n", {"y": "torqe"}, {}, 'no column "torqe" (did you mean "torque"?)'),
    ("speed,torque\n0,1\n0,2\n", {}, {}, "x must increase strictly: [0] = 0, [1] = 0"),
    ("speed,torque\n", {}, {}, "no rows of numbers after the header"),
    ("speed,torque\n0,1\n1,2\n", {"type": "hdf5"}, {}, 'must be "csv"'),
    ("speed,torque\n0,1\n1,2\n", {"file": "nothere.csv"}, {}, "no such file"),
    ("speed,torque\n0,1\n1,2\n", {}, {"x": [0.0, 1.0]}, "is given with a table"),
])
def test_bad_tables_from_csv_are_named(tmp_path, csv, table, params, message):
    path = table_diagram(tmp_path, csv, table, **params)
    with pytest.raises(blocksim.DiagramError) as e:
        blocksim.load(path)
    where, text = e.value.problems[0]
    assert where.startswith("/blocks/1/params/"), e.value.problems
    assert message in text, text
