"""Blocks written in Python: the same run as the ode block, errors that keep the rows."""
import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import blocksim


class VanDerPol(blocksim.Block):
    params = {"mu": 1.0, "x0": [2.0, 0.0]}

    def __init__(self, mu, x0):
        super().__init__()
        self.mu = mu
        self.declare_output("y", 2, feedthrough=False)
        self.declare_state(x0)

    def output(self, t, x, u):
        return x

    def derivatives(self, t, x, u):
        return [x[1], self.mu * (1 - x[0] ** 2) * x[1] - x[0]]


class Scale(blocksim.Block):
    """y = k u and its square, two outputs reading the input directly."""
    params = {"k": 2.0}

    def __init__(self, k):
        super().__init__()
        self.k = k
        self.declare_input("u", 1)
        self.declare_output("y", 1)
        self.declare_output("y2", 1)

    def output(self, t, x, u):
        return [self.k * u[0], (self.k * u[0]) ** 2]


class FailsLater(VanDerPol):
    def derivatives(self, t, x, u):
        if t > 1.0:
            raise ZeroDivisionError("the block gave up at t = %g" % t)
        return super().derivatives(t, x, u)


class WrongSize(VanDerPol):
    def output(self, t, x, u):
        return [1.0, 2.0, 3.0]


blocksim.register("test_vdp", VanDerPol)
blocksim.register("test_scale", Scale)
blocksim.register("test_fails_later", FailsLater)
blocksim.register("test_wrong_size", WrongSize)

SIM = {"t_final": 10, "solver": "bdf", "rtol": 1e-9, "atol": 1e-11, "output_interval": 0.1}


def one(block):
    return json.dumps({"name": "t", "blocks": [block], "connections": [], "simulation": SIM})


def test_van_der_pol_in_python_matches_the_ode_block():
    py = blocksim.loads(one({"name": "v", "type": "test_vdp", "params": {"mu": 2.0}})).run()
    ode = blocksim.loads(one({"name": "v", "type": "ode", "params": {
        "states": {"x": 2.0, "v": 0.0}, "constants": {"mu": 2.0},
        "derivatives": {"x": "v", "v": "mu*(1-x^2)*v - x"}}})).run()
    assert py.complete and ode.complete, py.reason + ode.reason
    # Both runs' own grids: compare at the common output times (events none, so the same).
    grid = np.arange(0, 10.0001, 0.1)
    y = py["v.y"]
    for k, name in enumerate(("v.x", "v.v")):
        a = np.interp(grid, py.t, y[:, k])
        b = np.interp(grid, ode.t, ode[name])
        assert np.max(np.abs(a - b)) < 1e-5, name
    assert abs(y[-1, 0]) > 0.1  # a limit cycle, not a decay to zero


def test_inputs_and_several_outputs():
    d = {"name": "s", "blocks": [{"name": "src", "type": "sine", "params": {"omega": 3.0}},
                                 {"name": "s", "type": "test_scale", "params": {"k": 3.0}}],
         "connections": [{"from": "src.y", "to": "s.u"}], "simulation": dict(SIM, t_final=1),
         "log": ["s.y", "s.y2"]}
    r = blocksim.loads(json.dumps(d)).run()
    assert r.complete, r.reason
    assert np.allclose(r["s.y"], 3 * np.sin(3 * r.t), atol=1e-12)
    assert np.allclose(r["s.y2"], (3 * np.sin(3 * r.t)) ** 2, atol=1e-12)


def test_an_exception_ends_the_run_with_its_traceback_and_keeps_the_rows():
    r = blocksim.loads(one({"name": "v", "type": "test_fails_later"})).run()
    assert not r.complete
    assert "ZeroDivisionError: the block gave up" in r.reason and "Traceback" in r.reason, r.reason
    assert len(r.t) > 5 and 0.9 <= r.t[-1] <= 1.0 + 1e-9


def test_a_result_of_the_wrong_size_is_named():
    r = blocksim.loads(one({"name": "v", "type": "test_wrong_size"})).run()
    assert not r.complete and "expected 2 number(s)" in r.reason, r.reason


def test_parameters_are_checked_as_a_builtin_blocks_are():
    with pytest.raises(blocksim.DiagramError) as e:
        blocksim.loads(one({"name": "v", "type": "test_vdp", "params": {"mu": "fast"}}))
    assert any(where == "/blocks/0/params/mu" for where, _ in e.value.problems), e.value.problems
    with pytest.raises(TypeError):
        blocksim.register("not_a_block", dict)


def test_sweeps_refuse_python_blocks(tmp_path):
    f = tmp_path / "vdp.json"
    f.write_text(one({"name": "v", "type": "test_vdp"}))
    with pytest.raises(ValueError, match="Python"):
        blocksim.sweep(blocksim.load(f), grid={"v.mu": [1, 2]})


CHILD = r"""
import sys, time, json, blocksim
class Slow(blocksim.Block):
    def __init__(self):
        super().__init__()
        self.declare_output("y", 1, feedthrough=False)
        self.declare_state([1.0])
    def output(self, t, x, u):
        return x
    def derivatives(self, t, x, u):
        return [-x[0]]
blocksim.register("slow", Slow)
d = blocksim.loads(json.dumps({"name": "s", "blocks": [{"name": "s", "type": "slow"}], "connections": [],
                               "simulation": {"t_final": 1e6, "solver": "rk4", "dt": 1e-3,
                                              "output_interval": 1.0}}))
print("ready", flush=True)
try:
    d.run()
except KeyboardInterrupt as e:
    print("interrupted", len(e.result.t), e.result.complete, time.monotonic(), flush=True)
"""


def test_ctrl_c_stops_a_run_of_python_blocks():
    p = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE, text=True, env=dict(os.environ))
    try:
        assert p.stdout.readline().strip() == "ready"
        time.sleep(1.0)
        sent = time.monotonic()
        p.send_signal(signal.SIGINT)
        out, _ = p.communicate(timeout=30)
    finally:
        p.kill()
        p.wait()
    words = out.split()
    assert words[0] == "interrupted", out
    assert int(words[1]) > 1 and words[2] == "False"
    assert float(words[3]) - sent < 0.5


class Relay(blocksim.Block):
    """A relay with hysteresis: on (1) when u rises through `on`, off (0) when it falls
    through `off`; the switches are events found by zero crossings."""
    params = {"on": 0.5, "off": -0.5}

    def __init__(self, on, off):
        super().__init__()
        self.on, self.off = on, off
        self.declare_input("u", 1)
        self.declare_output("y", 1)
        self.declare_zero_crossings(["on", "off"])
        self.declare_modes([0])

    def output(self, t, x, u):
        return [float(self.modes[0])]

    def zero_crossings(self, t, x, u):
        return [u[0][0] - self.on, u[0][0] - self.off]

    def update_modes(self, t, x, u, crossed, modes):
        if crossed[0] > 0:
            return [1]
        if crossed[1] < 0:
            return [0]
        return None


blocksim.register("test_relay", Relay)


def test_modes_and_zero_crossings_switch_at_the_analytic_times():
    # u = sin(t): on at asin(0.5) + 2 pi k, off at pi + asin(0.5) + 2 pi k. The diagram has
    # no dynamics to hold the step short, and a step over a whole crossing and back would
    # hide it: max_step 0.05.
    d = {"name": "r", "blocks": [{"name": "src", "type": "sine"}, {"name": "r", "type": "test_relay"}],
         "connections": [{"from": "src.y", "to": "r.u"}], "simulation": dict(SIM, t_final=10, max_step=0.05),
         "log": ["r.y"]}
    r = blocksim.loads(json.dumps(d)).run()
    assert r.complete, r.reason
    y, t, ev = r["r.y"], r.t, r.event
    switches = [t[i] for i in range(1, len(t)) if y[i] != y[i - 1]]
    a = math.asin(0.5)
    expected = sorted([a, a + 2 * math.pi, math.pi + a, 3 * math.pi + a])
    assert len(switches) == len(expected), switches
    assert np.max(np.abs(np.array(switches) - expected)) < 1e-8
    # Every crossing of either level is an event (4 of 0.5, 3 of -0.5 in [0, 10]); 4 switch.
    assert r.stats["events"]["state_events"] == 7 and (ev == 1).sum() == 7
