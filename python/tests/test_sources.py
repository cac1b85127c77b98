"""The sources ramp, pulse, chirp and clock against their formulas on every row."""
import json
import math

import numpy as np
import scipy.signal

import blocksim


def run(block, t_final=3.0, **sim):
    d = {"name": "src", "blocks": [dict(block, name="s")], "connections": [], "log": ["s.y"],
         "simulation": dict({"t_final": t_final, "output_interval": 0.01}, **sim)}
    r = blocksim.loads(json.dumps(d)).run()
    assert r.complete, r.reason
    return r


def test_ramp():
    r = run({"type": "ramp", "params": {"slope": [2.0, -1.0], "start": 0.5, "offset": 1.0}})
    t, y = r.t, r["s.y"]
    expected = np.where(t[:, None] < 0.5, 1.0, 1.0 + np.array([2.0, -1.0]) * (t[:, None] - 0.5))
    assert np.max(np.abs(y - expected)) < 1e-12
    assert 0.5 in t  # the start is a breakpoint, a row


def test_pulse_edges_are_breakpoints_and_values_follow_the_duty():
    period, duty, delay = 0.3, 0.25, 0.2
    r = run({"type": "pulse", "params": {"amplitude": 4.0, "low": -1.0, "period": period, "duty": duty,
                                         "delay": delay}})
    t, y = r.t, r["s.y"]
    edges = [delay + k * period + f * period for k in range(12) for f in (0, duty)]
    edges = [e for e in edges if 0 < e < 3.0]
    assert r.stats["events"]["time_events"] == len(edges)
    for e in edges:  # a row at every edge (to rounding of k period)
        assert np.min(np.abs(t - e)) < 1e-12, e
    # Away from the edges (where the left and right limits differ) the value is the formula's.
    keep = np.array([np.min(np.abs(np.array(edges) - x)) > 1e-9 for x in t])
    phase = np.mod(t - delay, period)
    expected = np.where((t >= delay) & (phase < duty * period), 4.0, -1.0)
    assert np.array_equal(y[keep], expected[keep])
    # At each edge the row after the event has the value after the edge.
    after = r.event == 2
    assert np.array_equal(y[after], np.where(np.isclose(np.mod(t[after] - delay, period), 0, atol=1e-9)
                                             | np.isclose(np.mod(t[after] - delay, period), period, atol=1e-9),
                                             4.0, -1.0))


def test_chirp_is_scipys():
    for method, f0, f1 in (("linear", 0.5, 5.0), ("logarithmic", 0.5, 5.0), ("logarithmic", 2.0, 2.0)):
        r = run({"type": "chirp", "params": {"f0": f0, "f1": f1, "t1": 2.0, "method": method, "phi": 30.0,
                                             "amplitude": 1.5}}, output_interval=0.001)
        expected = 1.5 * scipy.signal.chirp(r.t, f0=f0, t1=2.0, f1=f1, method=method, phi=30.0)
        assert np.max(np.abs(r["s.y"] - expected)) < 1e-9, method


def test_clock_is_t_and_a_bad_chirp_is_named():
    r = run({"type": "clock"})
    assert np.max(np.abs(r["s.y"] - r.t)) < 1e-12  # the rows carry the decimal grid time
    try:
        run({"type": "chirp", "params": {"method": "logarithmic", "f0": 0.0}})
    except blocksim.DiagramError as e:
        assert e.problems[0][0] == "/blocks/0/params/f0" and "> 0" in e.problems[0][1]
    else:
        raise AssertionError("a logarithmic chirp from 0 Hz was accepted")
