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


def two(blocks, connections, log, t_final=10.0):
    d = {"name": "b", "blocks": blocks, "connections": connections, "log": log,
         "simulation": {"t_final": t_final, "output_interval": 0.01, "max_step": 0.05, "rtol": 1e-10,
                        "atol": 1e-12}}
    r = blocksim.loads(json.dumps(d)).run()
    assert r.complete, r.reason
    return r


def test_relay_switches_at_its_points_with_hysteresis():
    for initial, start in (("off", 0.0), ("on", 2.0)):
        r = two([{"name": "src", "type": "sine"},
                 {"name": "r", "type": "relay", "params": {"on": 0.5, "off": -0.5, "on_value": 2.0,
                                                          "initial": initial}}],
                [{"from": "src.y", "to": "r.u"}], ["r.y"])
        y, t = r["r.y"], r.t
        assert y[0] == start
        switches = [t[i] for i in range(1, len(t)) if y[i] != y[i - 1]]
        a = math.asin(0.5)
        expected = [a, math.pi + a, 2 * math.pi + a, 3 * math.pi + a]
        if initial == "on":  # already on at the start: the first switch is off
            expected = expected[1:]
        assert len(switches) == len(expected), (initial, switches)
        assert np.max(np.abs(np.array(switches) - expected)) < 1e-8


def test_switch_passes_u1_while_the_control_is_above_the_threshold():
    r = two([{"name": "c", "type": "sine"}, {"name": "t", "type": "clock"},
             {"name": "k", "type": "constant", "params": {"value": -1.0}},
             {"name": "s", "type": "switch", "params": {"threshold": 0.1}}],
            [{"from": "t.y", "to": "s.u1"}, {"from": "c.y", "to": "s.control"}, {"from": "k.y", "to": "s.u2"}],
            ["s.y", "c.y"])
    y, t, c = r["s.y"], r.t, r["c.y"]
    keep = (r.event != 1) & (np.abs(c - 0.1) > 1e-9)
    assert np.max(np.abs(y[keep] - np.where(c[keep] >= 0.1, t[keep], -1.0))) < 1e-12
    b = math.asin(0.1)
    crossings = [b, math.pi - b, 2 * math.pi + b, 3 * math.pi - b]
    assert r.stats["events"]["state_events"] == len(crossings)
    ev = t[r.event == 1]
    assert np.max(np.abs(ev - crossings)) < 1e-8


def test_abs_and_product_and_a_division_by_zero():
    r = two([{"name": "s", "type": "sine", "params": {"amplitude": [1.0, 2.0], "bias": [0.3, 0.0]}},
             {"name": "a", "type": "abs", "params": {"size": 2}},
             {"name": "k", "type": "constant", "params": {"value": [2.0, 4.0]}},
             {"name": "p", "type": "product", "params": {"ops": "*/", "size": 2}}],
            [{"from": "s.y", "to": "a.u"}, {"from": "a.y", "to": "p.u1"}, {"from": "k.y", "to": "p.u2"}],
            ["s.y", "a.y", "p.y"])
    s, a, p = r["s.y"], r["a.y"], r["p.y"]
    assert np.max(np.abs(a - np.abs(s))) < 1e-12
    assert np.max(np.abs(p - np.abs(s) / [2.0, 4.0])) < 1e-12
    # Each sign change of each element is an event: sin t + 0.3 and 2 sin t on [0, 10].
    t = np.linspace(0, 10, 200001)
    changes = sum(int(np.sum(np.diff(np.sign(f)) != 0)) for f in (np.sin(t) + 0.3, 2 * np.sin(t)[1:]))
    assert r.stats["events"]["state_events"] == changes
    bad = {"name": "z", "blocks": [{"name": "k", "type": "constant", "params": {"value": 1.0}},
                                   {"name": "s", "type": "step", "params": {"time": 0.5, "before": 1.0,
                                                                             "after": 0.0}},
                                   {"name": "p", "type": "product", "params": {"ops": "*/"}}],
           "connections": [{"from": "k.y", "to": "p.u1"}, {"from": "s.y", "to": "p.u2"}],
           "simulation": {"t_final": 1.0}}
    r = blocksim.loads(json.dumps(bad)).run()
    assert not r.complete and "division by zero: input u2[0] is 0 at t = 0.5" in r.reason, r.reason
    assert len(r.t) > 10
