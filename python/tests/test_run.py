"""Diagram.run against the command line: the same rows, the same results folder."""
import csv
import gc
import json

import numpy as np
import pytest

import blocksim
from conftest import FIG5, cli


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    # float() of the CSV's shortest round-trip text gives back the double written.
    return header, np.array([[float(x) for x in r] for r in body])


def stable_stats(s):
    s = dict(s)
    for k in ("wall_time_s", "peak_memory_mib"):
        s.pop(k, None)
    return s


def test_run_equals_the_cli_signals_csv_bit_for_bit(exe, tmp_path):
    cli(exe, "run", FIG5, "--out", tmp_path / "cli", "-q", "--t-final", "2")
    header, data = read_csv(tmp_path / "cli" / "signals.csv")
    r = blocksim.load(FIG5).run(t_final=2)
    assert r.complete and r.reason == ""
    assert header == ["t", "event"] + r.columns
    assert data.shape == (len(r.t), 2 + len(r.columns))
    assert np.array_equal(data[:, 0], r.t)
    assert np.array_equal(data[:, 1], r.event)
    assert np.array_equal(data[:, 2:], r.values)
    # A signal is its columns of the rows.
    c = r.columns.index("plant.y[0]")
    assert np.array_equal(r["plant.y"], r.values[:, c:c + 2])
    assert r.stats["rows"] == len(r.t)
    assert sum(e["count"] for e in r.events) == r.stats["events"]["state_events"] > 0


def test_out_writes_the_folder_the_cli_writes(exe, tmp_path):
    cli(exe, "run", FIG5, "--out", tmp_path / "cli", "-q", "--t-final", "1", "--format", "csv,hdf5")
    r = blocksim.load(FIG5).run(t_final=1, out=tmp_path / "py", formats=["csv", "hdf5"])
    names = sorted(p.name for p in (tmp_path / "cli").iterdir())
    assert names == sorted(p.name for p in (tmp_path / "py").iterdir())
    for n in ("signals.csv", "diagram.json", "diagram.flat.json"):
        assert (tmp_path / "cli" / n).read_bytes() == (tmp_path / "py" / n).read_bytes(), n
    a = json.loads((tmp_path / "cli" / "stats.json").read_text())
    b = json.loads((tmp_path / "py" / "stats.json").read_text())
    assert stable_stats(a) == stable_stats(b)
    assert stable_stats(r.stats) == stable_stats(b)


def test_settings_and_overrides_reach_the_run():
    d = blocksim.load(FIG5, set={"controller.L": 70, "simulation.t_final": 0.5})
    r = d.run()
    assert r.stats["t_reached"] == pytest.approx(0.5)
    assert r.stats["t_final"] == 0.5
    r2 = d.run(t_final=0.25, rtol=1e-8, solver="bdf")
    assert r2.stats["t_reached"] == pytest.approx(0.25)
    assert r2.stats["solver"]["rtol"] == 1e-8
    # L changes the estimator: the estimates differ from the shipped L's.
    r3 = blocksim.load(FIG5, set={"simulation.t_final": 0.5}).run()
    assert not np.array_equal(r["controller/estimator.eta_hat"], r3["controller/estimator.eta_hat"])


def test_log_replaces_the_logged_signals():
    r = blocksim.load(FIG5).run(t_final=0.2, log=["plant.y", "controller/law.u:10"])
    assert r.signals == ["plant.y", "controller/law.u"]
    u = r["controller/law.u"]
    assert np.isnan(u).any() and not np.isnan(r["plant.y"]).any()


def test_arrays_are_read_only_views_that_outlive_the_result():
    r = blocksim.load(FIG5).run(t_final=0.2)
    y1, y2, t = r["plant.y"], r["plant.y"], r.t
    assert y1.__array_interface__["data"][0] == y2.__array_interface__["data"][0]
    assert np.shares_memory(y1, r.values)
    assert not y1.flags.writeable and not t.flags.writeable
    with pytest.raises(ValueError):
        y1[0, 0] = 1.0
    expected = float(y1.sum())
    del r, y2
    gc.collect()
    assert float(y1.sum()) == expected and t[0] == 0.0


def test_a_failing_run_keeps_its_rows():
    r = blocksim.load(FIG5).run(t_final=1, state_limit=500)  # the observer's peak passes 500
    assert not r.complete
    assert "state" in r.reason or "limit" in r.reason or "diverg" in r.reason
    assert 0 < len(r.t) and r.t[-1] < 1.0
    assert r.stats["complete"] is False


def test_bad_input_raises_with_the_json_path(tmp_path):
    with pytest.raises(blocksim.DiagramError) as e:
        blocksim.load(FIG5, set={"plant.m9": 1})
    assert any("m9" in where for where, _ in e.value.problems)
    text = json.dumps({"blocks": [{"name": "g", "type": "gain", "params": {"k": "x"}}], "connections": []})
    with pytest.raises(blocksim.DiagramError) as e:
        blocksim.loads(text)
    assert any(where.startswith("/blocks/0/params/k") for where, _ in e.value.problems), e.value.problems
    with pytest.raises(blocksim.DiagramError) as e:
        blocksim.load(FIG5).run(rtol=-1)
    assert e.value.problems == [("rtol=", "rtol must be > 0, got -1")]
    with pytest.raises(TypeError, match="rtoll"):
        blocksim.load(FIG5).run(rtoll=1e-3)
    with pytest.raises(blocksim.DiagramError, match="unknown format"):
        blocksim.load(FIG5).run(t_final=0.1, out=tmp_path / "x", formats=["xlsx"])
    with pytest.raises(blocksim.DiagramError):
        blocksim.load(tmp_path / "missing.json")


def test_block_types_are_the_clis(exe):
    # Types registered from Python (by other tests of this session) say so, and only they.
    ours = [t for t in blocksim.block_types() if t["origin"] != "Python"]
    assert ours == json.loads(cli(exe, "blocks", "--json").stdout)


def test_to_pandas_has_the_csv_columns():
    r = blocksim.load(FIG5).run(t_final=0.1)
    df = r.to_pandas()
    assert list(df.columns) == ["event"] + r.columns
    assert np.array_equal(df.index.to_numpy(), r.t)
    assert np.array_equal(df["plant.y[1]"].to_numpy(), r["plant.y"][:, 1])


def test_the_gil_is_released_while_a_run_integrates():
    # Another Python thread keeps running during the run: with the GIL held by run() it
    # could not tick at all until run() returned.
    import threading
    import time
    d = blocksim.load(FIG5)
    ticks, stop = [], threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.001)

    th = threading.Thread(target=tick)
    th.start()
    time.sleep(0.05)
    t0 = time.monotonic()
    r = d.run(t_final=3, max_step=1e-5)  # 3e5 steps at least: long enough to watch
    t1 = time.monotonic()
    stop.set()
    th.join()
    assert r.complete and t1 - t0 > 0.2
    during = [t for t in ticks if t0 + 0.05 < t < t1 - 0.05]
    assert len(during) > 0.2 * (t1 - t0 - 0.1) / 0.001, (len(during), t1 - t0)
