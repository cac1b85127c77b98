"""from_file: a time series from CSV or HDF5, checked against numpy and scipy's
interpolants, and a run's own results replayed."""
import json
import os

import h5py
import numpy as np
import pytest
import scipy.interpolate

import blocksim


def write(path, d):
    path.write_text(json.dumps(d))
    return path


def source_run(tmp_path):
    """A run with a smooth 2-wide signal and a step at t = 1 (an event: t = 1 twice)."""
    d = {"name": "a", "blocks": [
        {"name": "s", "type": "sine", "params": {"amplitude": [1.0, 2.0], "omega": [1.0, 3.0]}},
        {"name": "st", "type": "step", "params": {"time": 1.0}}],
        "log": ["s.y", "st.y"], "simulation": {"t_final": 2.0, "output_interval": 0.1}}
    r = blocksim.load(write(tmp_path / "a.json", d)).run(out=tmp_path / "ra", formats=["csv", "hdf5"])
    assert r.complete, r.reason
    return r


def replay(tmp_path, data, interpolation="linear", extrapolation="clip", t_final=2.0, times=None):
    d = {"name": "b", "blocks": [{"name": "f", "type": "from_file", "params": {
        "data": data, "interpolation": interpolation, "extrapolation": extrapolation}}],
        "log": ["f.y"], "simulation": {"t_final": t_final, "output_interval": 0.01}}
    if times is not None:
        d["simulation"]["output_times"] = list(times)
        del d["simulation"]["output_interval"]
    return blocksim.load(write(tmp_path / "b.json", d)).run()


def test_a_runs_own_csv_and_hdf5_replay_it(tmp_path):
    a = source_run(tmp_path)
    samples = a.event == 0
    ta = a.t[samples]
    mid = (ta[1:] + ta[:-1]) / 2
    times = np.sort(np.concatenate([ta, mid]))
    csv = replay(tmp_path, {"type": "csv", "file": "ra/signals.csv", "columns": ["s.y[0]", "s.y[1]", "st.y[0]"]},
                 times=times)
    h5 = replay(tmp_path, {"type": "hdf5", "file": "ra/signals.h5", "dataset": "/signals/s.y"}, times=times)
    assert csv.complete and h5.complete, (csv.reason, h5.reason)
    y, yh = csv["f.y"], h5["f.y"]
    rows = csv.event == 0
    t = csv.t[rows]
    # At the samples: the run's values exactly; between them: numpy.interp of the samples.
    for j, col in enumerate([a["s.y"][samples, 0], a["s.y"][samples, 1], a["st.y"][samples]]):
        assert np.max(np.abs(y[rows, j] - np.interp(t, ta, col))) < 1e-13
    # (but at t_final, which blocks see from the left, a segment's end: there to 1 ulp-ish)
    at_samples = np.isin(t, ta[:-1])
    assert np.array_equal(y[rows][at_samples, :2], a["s.y"][samples][:-1])
    assert np.max(np.abs(y[rows][-1, :2] - a["s.y"][samples][-1])) < 1e-14
    # The same numbers from either file (CSV's text reads back to the same doubles).
    assert np.array_equal(yh, y[:, :2])
    # The step at t = 1 is a jump in the data, a time breakpoint of the replay: the rows
    # just before and after it have the step's two values.
    before = (csv.event == 1) & (np.abs(csv.t - 1.0) < 1e-12)
    after = (csv.event == 2) & (np.abs(csv.t - 1.0) < 1e-12)
    assert y[before, 2].tolist() == [0.0] and y[after, 2].tolist() == [1.0]


def series(tmp_path, t, v, name="m.csv"):
    (tmp_path / name).write_text("time,u,w\n" + "".join(f"{a!r},{b!r},{c!r}\n" for a, (b, c) in zip(t, v)))
    return {"type": "csv", "file": name, "time": "time", "columns": ["u", "w"]}


@pytest.fixture
def measured(tmp_path):
    rng = np.random.default_rng(4)
    t = np.cumsum(rng.uniform(0.05, 0.3, 12))
    v = np.column_stack([np.sin(3 * t), rng.normal(size=12)])
    return t, v, series(tmp_path, t, v)


def test_pchip_is_scipys(tmp_path, measured):
    t, v, data = measured
    r = replay(tmp_path, data, interpolation="pchip", t_final=t[-1])
    assert r.complete, r.reason
    inside = r.t >= t[0]
    expected = scipy.interpolate.PchipInterpolator(t, v)(r.t[inside])
    assert np.max(np.abs(r["f.y"][inside] - expected)) < 1e-12
    assert np.array_equal(r["f.y"][~inside], np.tile(v[0], (int(np.sum(~inside)), 1)))  # clipped before t0


def test_zoh_holds_each_sample_with_a_breakpoint_at_each(tmp_path, measured):
    t, v, data = measured
    r = replay(tmp_path, data, interpolation="zoh", t_final=t[-1] + 0.5)
    assert r.complete, r.reason
    k = np.maximum(np.searchsorted(t, r.t, side="right") - 1, 0)
    rows = r.event != 1  # a row just before a breakpoint holds the previous sample
    assert np.array_equal(r["f.y"][rows], v[k[rows]])
    assert np.array_equal(r.t[r.event == 2], t)  # every sample an event instant (t[0] > 0)


def test_linear_extrapolation_continues_the_end_segments(tmp_path, measured):
    t, v, data = measured
    r = replay(tmp_path, data, extrapolation="linear", t_final=t[-1] + 1.0)
    assert r.complete, r.reason
    out = r.t > t[-1]
    slope = (v[-1] - v[-2]) / (t[-1] - t[-2])
    assert np.max(np.abs(r["f.y"][out] - (v[-1] + np.outer(r.t[out] - t[-1], slope)))) < 1e-12
    before = r.t < t[0]
    slope0 = (v[1] - v[0]) / (t[1] - t[0])
    assert np.max(np.abs(r["f.y"][before] - (v[0] + np.outer(r.t[before] - t[0], slope0)))) < 1e-12


def test_error_extrapolation_stops_the_run_where_the_data_ends(tmp_path, measured):
    t, v, data = measured
    (tmp_path / "late.csv").write_text("time,u,w\n" + "".join(f"{a!r},1,2\n" for a in [0.0, 0.5, 1.0]))
    r = replay(tmp_path, dict(data, file="late.csv"), extrapolation="error", t_final=2.0)
    assert not r.complete
    assert "from_file: t = " in r.reason and "is outside the data's times [0, 1]" in r.reason, r.reason
    assert 1.0 <= r.t[-1] < 1.02


def load_error(tmp_path, data):
    d = {"name": "b", "blocks": [{"name": "f", "type": "from_file", "params": {"data": data}}]}
    with pytest.raises(blocksim.DiagramError) as e:
        blocksim.load(write(tmp_path / "b.json", d))
    return e.value.problems


def test_a_data_file_outside_the_diagrams_folder_is_refused(tmp_path):
    (tmp_path / "d").mkdir()
    (tmp_path / "x.csv").write_text("t,u\n0,1\n1,2\n")
    os.symlink(tmp_path / "x.csv", tmp_path / "d" / "link.csv")
    for f in ["../x.csv", str(tmp_path / "x.csv"), "link.csv"]:
        d = {"name": "b", "blocks": [{"name": "f", "type": "from_file",
                                      "params": {"data": {"type": "csv", "file": f, "columns": ["u"]}}}]}
        with pytest.raises(blocksim.DiagramError) as e:
            blocksim.load(write(tmp_path / "d" / "b.json", d))
        problems = e.value.problems
        assert len(problems) == 1, problems
        assert problems[0][0] == "/blocks/0/params/data/file"
        assert "is outside the diagram's folder" in problems[0][1], problems
    # Below the folder is fine.
    (tmp_path / "d" / "sub").mkdir()
    (tmp_path / "d" / "sub" / "x.csv").write_text("t,u\n0,1\n1,2\n")
    d = {"name": "b", "blocks": [{"name": "f", "type": "from_file",
                                  "params": {"data": {"type": "csv", "file": "sub/x.csv", "columns": ["u"]}}}]}
    assert blocksim.load(write(tmp_path / "d" / "b.json", d)).run(t_final=1.0).complete


@pytest.mark.parametrize("csv,data,message", [
    ("t,u\n0,1\n1,2\n0.5,3\n", {}, "times must increase (a time may appear twice, a jump): row 2 has t = 0.5 after 1"),
    ("t,u\n0,1\n1,2\n1,3\n1,4\n", {}, "row 3 has t = 1 after 1 twice"),
    ("t,u\n0,1\n1,2\n", {"columns": ["uu"]}, 'no column "uu" (did you mean "u"?)'),
    ("t,u\n0,1\n1,2\n", {"time": "time"}, 'no column "time"'),
    ("t,u\n0,1\n1,nan\n", {}, 'x.csv:3:2: "nan" is not a finite number (column "u")'),
    ("t,u\n0,1\n", {}, "needs at least 2 distinct times"),
    ("t,u\n0,1\n1,2\n", {"columns": []}, "must be a non-empty list of column names"),
    ("t,u\n0,1\n1,2\n", {"type": "xls"}, 'must be "csv" or "hdf5"'),
    ("t,u\n0,1\n1,2\n", {"dataset": "/u"}, "is not a key of csv data (type, file, time, columns)"),
])
def test_bad_csv_data_is_named(tmp_path, csv, data, message):
    (tmp_path / "x.csv").write_text(csv)
    problems = load_error(tmp_path, dict({"type": "csv", "file": "x.csv", "columns": ["u"]}, **data))
    assert problems[0][0].startswith("/blocks/0/params/data"), problems
    assert message in problems[0][1], problems


def test_bad_hdf5_data_is_named(tmp_path):
    with h5py.File(tmp_path / "s.h5", "w") as f:
        f["t"] = np.array([0.0, 1.0, 2.0])
        f["signals/y"] = np.ones((3, 2))
        f["signals/short"] = np.ones(2)
        f["signals/ints"] = np.ones(3, dtype=np.int32)
    (tmp_path / "text.h5").write_text("not hdf5")
    cases = [({"dataset": "/signals/nope"}, 'no dataset "/signals/nope"'),
             ({"dataset": "/nogroup/y"}, 'no dataset "/nogroup/y"'),
             ({"dataset": "/signals/short"}, "3 times, the dataset has 2 rows"),
             ({"dataset": "/signals/ints"}, "is not a dataset of floating-point numbers"),
             ({"dataset": "/signals"}, 'is not a dataset'),
             ({"dataset": "signals/y"}, "must be an absolute path"),
             ({"file": "text.h5"}, "not an HDF5 file"),
             ({"file": "none.h5"}, "no such file")]
    for data, message in cases:
        problems = load_error(tmp_path, dict({"type": "hdf5", "file": "s.h5", "dataset": "/signals/y"}, **data))
        assert problems[0][0] == "/blocks/0/params/data/file", problems
        assert message in problems[0][1], (data, problems)
    d = {"name": "b", "blocks": [{"name": "f", "type": "from_file",
                                  "params": {"data": {"type": "hdf5", "file": "s.h5", "dataset": "/signals/y"}}}],
         "log": ["f.y"]}
    r = blocksim.load(write(tmp_path / "ok.json", d)).run(t_final=2.0)
    assert r.complete and np.all(r["f.y"] == 1.0)
