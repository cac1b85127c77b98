"""sign, dead_zone, min_max, selector, rate_limiter and backlash against closed forms and
independent computations, on every row."""
import json
import math

import numpy as np

import blocksim


def run(blocks, connections, log, t_final=10.0, **sim):
    d = {"name": "b", "blocks": blocks, "connections": connections, "log": log,
         "simulation": dict({"t_final": t_final, "output_interval": 0.01, "max_step": 0.05, "rtol": 1e-10,
                             "atol": 1e-12}, **sim)}
    r = blocksim.loads(json.dumps(d)).run()
    assert r.complete, r.reason
    return r


def sine_into(block, amplitude=1.0, bias=0.0, **kw):
    return run([{"name": "s", "type": "sine", "params": {"amplitude": amplitude, "bias": bias}},
                dict(block, name="b")], [{"from": "s.y", "to": "b.u"}], ["s.y", "b.y"], **kw)


def crossings(f, t0, t1):
    """The roots of f on [t0, t1], found on a fine grid and refined by bisection."""
    t = np.linspace(t0, t1, 100001)
    v = f(t)
    out = []
    for i in np.nonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0)[0]:
        a, b = t[i], t[i + 1]
        for _ in range(60):
            m = 0.5 * (a + b)
            a, b = (a, m) if np.sign(f(np.array([a]))[0]) != np.sign(f(np.array([m]))[0]) else (m, b)
        out.append(0.5 * (a + b))
    return out


def test_sign_is_numpys_and_each_change_is_an_event():
    r = sine_into({"type": "sign"}, bias=0.3)
    s, y = r["s.y"], r["b.y"]
    keep = np.abs(s) > 1e-9  # at a located crossing s is a tolerance from 0 on either side
    assert np.array_equal(y[keep], np.sign(s[keep]))
    roots = crossings(lambda t: np.sin(t) + 0.3, 0, 10)
    assert r.stats["events"]["state_events"] == len(roots)
    assert np.max(np.abs(r.t[r.event == 1] - roots)) < 1e-8
    # A zero input reads 0.
    z = run([{"name": "k", "type": "constant", "params": {"value": 0.0}}, {"name": "b", "type": "sign"}],
            [{"from": "k.y", "to": "b.u"}], ["b.y"], t_final=1.0)
    assert np.all(z["b.y"] == 0.0)


def test_dead_zone_is_the_closed_form():
    r = sine_into({"type": "dead_zone", "params": {"lower": -0.2, "upper": 0.5}}, amplitude=2.0)
    s, y = r["s.y"], r["b.y"]
    expected = np.where(s > 0.5, s - 0.5, np.where(s < -0.2, s + 0.2, 0.0))
    assert np.max(np.abs(y - expected)) < 1e-9
    edges = crossings(lambda t: 2 * np.sin(t) - 0.5, 0, 10) + crossings(lambda t: 2 * np.sin(t) + 0.2, 0, 10)
    assert r.stats["events"]["state_events"] == len(edges)


def test_min_max_elementwise_and_over_elements():
    blocks = [{"name": "a", "type": "sine", "params": {"amplitude": [1.0, 2.0]}},
              {"name": "c", "type": "clock"},
              {"name": "m", "type": "mux", "params": {"sizes": [1, 1]}},
              {"name": "k", "type": "constant", "params": {"value": [0.5, -0.5]}},
              {"name": "mx", "type": "min_max", "params": {"inputs": 3, "size": 2}},
              {"name": "mn", "type": "min_max", "params": {"function": "min", "inputs": 1, "size": 2}},
              {"name": "g", "type": "gain", "params": {"k": -0.1, "size": 2}}]
    conns = [{"from": "a.y", "to": "mx.u1"}, {"from": "k.y", "to": "mx.u2"}, {"from": "c.y", "to": "m.u1"},
             {"from": "c.y", "to": "m.u2"}, {"from": "m.y", "to": "g.u"}, {"from": "g.y", "to": "mx.u3"},
             {"from": "a.y", "to": "mn.u"}]
    r = run(blocks, conns, ["a.y", "mx.y", "mn.y", "g.y"])
    a, g = r["a.y"], r["g.y"]
    expected = np.maximum(np.maximum(a, [0.5, -0.5]), g)
    assert np.max(np.abs(r["mx.y"] - expected)) < 1e-9
    assert np.max(np.abs(r["mn.y"] - np.min(a, axis=1))) < 1e-9
    # Events: where the largest of element 0 and of element 1 changes hands, and where the
    # smaller of sin t and 2 sin t does (at their common zeros).
    t = np.linspace(0, 10, 400001)
    a0, a1 = np.sin(t), 2 * np.sin(t)
    c0 = np.argmax(np.stack([a0, 0.5 + 0 * t, -0.1 * t]), axis=0)
    c1 = np.argmax(np.stack([a1, -0.5 + 0 * t, -0.1 * t]), axis=0)
    cm = np.argmin(np.stack([a0, a1]), axis=0)
    changes = int(np.sum(np.diff(c0) != 0) + np.sum(np.diff(c1) != 0) + np.sum(np.diff(cm) != 0))
    assert r.stats["events"]["state_events"] == changes


def test_selector_picks_by_index_and_names_a_bad_index():
    r = run([{"name": "k", "type": "constant", "params": {"value": [10.0, 20.0, 30.0]}},
             {"name": "s", "type": "selector", "params": {"indices": [2, 0, 2], "size": 3}}],
            [{"from": "k.y", "to": "s.u"}], ["s.y"], t_final=0.1)
    assert np.all(r["s.y"] == [30.0, 10.0, 30.0])
    try:
        blocksim.loads(json.dumps({"name": "x", "blocks": [
            {"name": "s", "type": "selector", "params": {"indices": [0, 3], "size": 3}}], "connections": []}))
    except blocksim.DiagramError as e:
        assert e.problems[0][0] == "/blocks/0/params/indices", e.problems
        assert "[1] = 3 is not an index of u" in e.problems[0][1], e.problems
    else:
        raise AssertionError("an index past the input was accepted")


def test_rate_limiter_step_response_is_the_closed_form():
    tau, rise, fall = 1e-3, 2.0, -1.0
    r = run([{"name": "st", "type": "piecewise_constant",
              "params": {"initial": 0.0, "times": [0.5, 2.0], "values": [[1.0], [-1.0]]}},
             {"name": "b", "type": "rate_limiter", "params": {"rising": rise, "falling": fall, "time_constant": tau}}],
            [{"from": "st.y", "to": "b.u"}], ["b.y"], t_final=5.0)
    t, y = r.t, r["b.y"]
    # Rising at the limit from 0 until the lag's wanted slope (1 - y) / tau is the limit, then
    # the lag's exponential; falling likewise from (nearly) 1 to -1.
    t1 = 0.5 + (1 - rise * tau) / rise
    y2 = 1 - rise * tau * math.exp(-(2.0 - t1) / tau)
    t2 = 2.0 + (y2 - (-1 - fall * tau)) / -fall
    expected = np.piecewise(t, [t < 0.5, (t >= 0.5) & (t < t1), (t >= t1) & (t < 2.0), (t >= 2.0) & (t < t2), t >= t2],
                            [0.0, lambda s: rise * (s - 0.5), lambda s: 1 - rise * tau * np.exp(-(s - t1) / tau),
                             lambda s: y2 + fall * (s - 2.0), lambda s: -1 - fall * tau * np.exp(-(s - t2) / tau)])
    assert np.max(np.abs(y - expected)) < 1e-7
    assert r.stats["events"]["state_events"] == 2  # leaving each limit; the steps are breakpoints
    # Within the limits it follows a ramp a lag behind (a sine of slope <= 1 < 2: y = u - tau u').
    # It starts at the input's value when no `initial` is given.
    s = sine_into({"type": "rate_limiter", "params": {"rising": 2.0, "falling": -2.0, "time_constant": tau}},
                  bias=0.5)
    assert s["b.y"][0] == 0.5
    late = s.t > 0.1
    assert np.max(np.abs(s["b.y"][late] - (0.5 + np.sin(s.t[late]) - tau * np.cos(s.t[late])))) < 2 * tau**2


def ideal_backlash(u, y0, w):
    y = np.empty_like(u)
    prev = y0
    for k, v in enumerate(u):
        prev = min(max(prev, v - w / 2), v + w / 2)
        y[k] = prev
    return y


def test_backlash_approaches_the_ideal_as_the_lag_shrinks():
    errors = []
    for tau in (1e-3, 1e-4):
        r = sine_into({"type": "backlash", "params": {"width": 0.6, "time_constant": tau}},
                      output_interval=1e-3)
        u, y = r["s.y"], r["b.y"]
        errors.append(np.max(np.abs(y - ideal_backlash(u, 0.0, 0.6))))
        assert errors[-1] < 1.5 * tau  # the lag behind a driver of slope <= 1
    assert errors[1] < errors[0] / 5  # and it shrinks with tau
