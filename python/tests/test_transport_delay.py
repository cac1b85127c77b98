"""transport_delay against the method of steps: x'(t) = -x(t - 1), x = 1 for t <= 0, is a
polynomial of degree n + 1 on [n, n + 1] (x(2) = -1/2); a jump of the input reappears a
delay later as a time event; a loop closed only through a delay is a recurrence."""
import json
import math

import numpy as np
import pytest

import blocksim


def method_of_steps(t):
    """x(t) = sum_{k=0}^{n+1} (-1)^k (t - k + 1)^k / k! on [n, n + 1] (Bellman and Cooke)."""
    n = math.floor(t)
    return sum((-1) ** k * (t - k + 1) ** k / math.factorial(k) for k in range(0, n + 2))


def dde(**simulation):
    d = {"name": "dde", "blocks": [
        {"name": "x", "type": "integrator", "params": {"x0": 1.0}},
        {"name": "d", "type": "transport_delay", "params": {"delay": 1.0, "initial": 1.0}},
        {"name": "g", "type": "gain", "params": {"k": -1.0}}],
        "connections": [{"from": "x.y", "to": "d.u"}, {"from": "d.y", "to": "g.u"}, {"from": "g.y", "to": "x.u"}],
        "log": ["x.y", "d.y"], "simulation": dict({"t_final": 5.0, "output_interval": 0.01}, **simulation)}
    return blocksim.loads(json.dumps(d))


@pytest.mark.parametrize("solver,tolerance", [("bdf", 1e-8), ("adams", 1e-8), ("rk4", 1e-10)])
def test_x_prime_is_minus_x_a_second_ago(solver, tolerance):
    r = dde().run(solver=solver, rtol=1e-10, atol=1e-12, dt=1e-3)
    assert r.complete, r.reason
    x = r["x.y"]
    assert np.max(np.abs(x - [method_of_steps(t) for t in r.t])) < tolerance
    assert abs(x[np.abs(r.t - 2.0) < 1e-12][0] + 0.5) < tolerance
    # The delay's output is the state a second earlier (and 1 before t = 1).
    late = r.t >= 1.0
    assert np.max(np.abs(r["d.y"][late] - [method_of_steps(t - 1.0) for t in r.t[late]])) < tolerance
    assert np.all(r["d.y"][r.t < 1.0] == 1.0)
    # Breakpoints at t0 + 1, 2, 3: where the first, second and third derivatives jump (the
    # fourth's jump at 4 is left to the solver's error control).
    assert sorted(set(r.t[r.event == 2])) == [1.0, 2.0, 3.0]


def test_euler_converges_at_first_order():
    errors = []
    for dt in [1e-2, 5e-3]:
        r = dde().run(solver="euler", dt=dt)
        errors.append(np.max(np.abs(r["x.y"] - [method_of_steps(t) for t in r.t])))
    assert 1.8 < errors[0] / errors[1] < 2.2, errors


def test_a_jump_of_the_input_reappears_a_delay_later():
    d = {"name": "jump", "blocks": [
        {"name": "u", "type": "piecewise_constant", "params": {"initial": 1.0, "times": [0.3], "values": [[2.0]]}},
        {"name": "d", "type": "transport_delay", "params": {"delay": 0.5, "initial": -1.0}}],
        "connections": [{"from": "u.y", "to": "d.u"}], "log": ["d.y"],
        "simulation": {"t_final": 1.5, "output_interval": 0.05}}
    r = blocksim.loads(json.dumps(d)).run()
    assert r.complete, r.reason
    t, y = r.t, r["d.y"]
    rows = r.event == 0
    assert np.array_equal(y[rows], np.where(t[rows] < 0.5, -1.0, np.where(t[rows] < 0.8, 1.0, 2.0)))
    for tj, before, after in [(0.5, -1.0, 1.0), (0.8, 1.0, 2.0)]:
        at = np.abs(t - tj) < 1e-12
        assert y[at & (r.event == 1)].tolist() == [before] and y[at & (r.event == 2)].tolist() == [after], tj


def test_a_loop_closed_through_a_delay_alone_is_a_recurrence():
    """y(t) = 1 - y(t - 0.25), y = 0 before 0.25: 1 on [0.25, 0.5), 0 on [0.5, 0.75), ...
    (no algebraic loop: the delay has no direct feedthrough)."""
    d = {"name": "ring", "blocks": [
        {"name": "one", "type": "constant", "params": {"value": 1.0}},
        {"name": "s", "type": "sum", "params": {"signs": "+-"}},
        {"name": "d", "type": "transport_delay", "params": {"delay": 0.25}}],
        "connections": [{"from": "one.y", "to": "s.u1"}, {"from": "d.y", "to": "s.u2"}, {"from": "s.y", "to": "d.u"}],
        "log": ["d.y"], "simulation": {"t_final": 2.1, "output_interval": 0.05}}
    r = blocksim.loads(json.dumps(d)).run()
    assert r.complete, r.reason
    rows = r.event == 0
    k = np.floor(r.t[rows] / 0.25 + 1e-9)
    assert np.array_equal(r["d.y"][rows], (k % 2 == 1).astype(float)), r["d.y"][rows]


def test_a_fixed_step_longer_than_the_delay_is_refused():
    r = dde().run(solver="rk4", dt=2.0)
    assert not r.complete
    assert "longer than the shortest delay (a transport delay or a variable delay's min_delay), 1 s" in r.reason, r.reason


@pytest.mark.parametrize("params,message", [({"delay": 0.0}, "parameter delay must be in (0, 1000000000], got 0"),
                                            ({"initial": 1.0}, "delay")])
def test_bad_delays_are_named(params, message):
    d = {"name": "bad", "blocks": [{"name": "d", "type": "transport_delay", "params": params}]}
    with pytest.raises(blocksim.DiagramError) as e:
        blocksim.loads(json.dumps(d))
    assert e.value.problems[0][0].startswith("/blocks/0/params"), e.value.problems
    assert message in e.value.problems[0][1], e.value.problems


def test_the_results_files_have_the_rows_of_the_run(exe, tmp_path):
    """The command line's rows go through the writer thread, whose context has no history:
    a diagram with a delay has them evaluated on the solver's thread instead."""
    import pandas
    from conftest import cli
    path = tmp_path / "dde.json"
    d = dde()
    path.write_text(json.dumps({"name": "dde", "blocks": [
        {"name": "x", "type": "integrator", "params": {"x0": 1.0}},
        {"name": "d", "type": "transport_delay", "params": {"delay": 1.0, "initial": 1.0}},
        {"name": "g", "type": "gain", "params": {"k": -1.0}}],
        "connections": [{"from": "x.y", "to": "d.u"}, {"from": "d.y", "to": "g.u"}, {"from": "g.y", "to": "x.u"}],
        "log": ["x.y", "d.y"], "simulation": {"t_final": 5.0, "output_interval": 0.01}}))
    cli(exe, "run", path, "-o", tmp_path / "r", "-q")
    rows = pandas.read_csv(tmp_path / "r" / "signals.csv", float_precision="round_trip")
    r = d.run()
    assert np.array_equal(rows["d.y[0]"].values, r["d.y"]) and np.array_equal(rows["x.y[0]"].values, r["x.y"])


def test_continue_refuses_a_diagram_with_a_delay(exe, tmp_path):
    from conftest import cli
    path = tmp_path / "dde.json"
    path.write_text(json.dumps({"name": "dde", "blocks": [
        {"name": "x", "type": "integrator", "params": {"x0": 1.0}},
        {"name": "d", "type": "transport_delay", "params": {"delay": 1.0, "initial": 1.0}},
        {"name": "g", "type": "gain", "params": {"k": -1.0}}],
        "connections": [{"from": "x.y", "to": "d.u"}, {"from": "d.y", "to": "g.u"}, {"from": "g.y", "to": "x.u"}],
        "simulation": {"t_final": 2.0}}))
    cli(exe, "run", path, "-o", tmp_path / "a", "-q")
    p = cli(exe, "run", path, "--continue", tmp_path / "a", "--t-final", "3", "-o", tmp_path / "b", check=False)
    assert p.returncode != 0 and 'block "d" is a transport delay' in p.stderr, p.stderr


def variable(tau_block, u_block, max_delay=1.0, t_final=4.0, **simulation):
    d = {"name": "vd", "blocks": [u_block, tau_block,
                                  {"name": "d", "type": "variable_delay",
                                   "params": {"max_delay": max_delay, "initial": -1.0}}],
         "connections": [{"from": "u.y", "to": "d.u"}, {"from": "tau.y", "to": "d.tau"}],
         "log": ["u.y", "tau.y", "d.y"],
         "simulation": dict({"t_final": t_final, "output_interval": 0.01, "max_step": 0.01}, **simulation)}
    return blocksim.loads(json.dumps(d)).run()


def test_a_variable_delay_of_a_ramp_is_the_ramp_at_t_minus_tau():
    """u = t, tau = 0.5 + 0.25 sin t: y = t - tau(t) exactly (a line is its own
    polynomial), and the initial value while t - tau < 0."""
    r = variable({"name": "tau", "type": "sine", "params": {"amplitude": 0.25, "bias": 0.5}},
                 {"name": "u", "type": "ramp", "params": {"slope": 1.0}})
    assert r.complete, r.reason
    t, tau, y = r.t, r["tau.y"], r["d.y"]
    late = (t - tau >= 0) & (r.event != 1)  # the row before the event at t - tau = 0 is -1
    assert np.max(np.abs(y[late] - (t[late] - tau[late]))) < 1e-12
    assert np.all(y[~late] == -1.0) and np.sum(~late) > 10


def test_a_variable_delay_held_at_one_solves_the_dde():
    """tau = 1 from a constant: x'(t) = -x(t - 1) again, without breakpoints (the engine
    does not know the delay), to the steps' accuracy."""
    d = {"name": "vdde", "blocks": [
        {"name": "x", "type": "integrator", "params": {"x0": 1.0}},
        {"name": "tau", "type": "constant", "params": {"value": 1.0}},
        {"name": "d", "type": "variable_delay", "params": {"max_delay": 2.0, "initial": 1.0}},
        {"name": "g", "type": "gain", "params": {"k": -1.0}}],
        "connections": [{"from": "x.y", "to": "d.u"}, {"from": "tau.y", "to": "d.tau"}, {"from": "d.y", "to": "g.u"},
                        {"from": "g.y", "to": "x.u"}],
        "log": ["x.y"], "simulation": {"t_final": 5.0, "output_interval": 0.01, "max_step": 0.01,
                                       "rtol": 1e-10, "atol": 1e-12}}
    r = blocksim.loads(json.dumps(d)).run()
    assert r.complete, r.reason
    assert np.max(np.abs(r["x.y"] - [method_of_steps(t) for t in r.t])) < 1e-6
    assert abs(r["x.y"][np.abs(r.t - 2.0) < 1e-12][0] + 0.5) < 1e-6


def test_a_jump_reappears_as_an_event_where_t_minus_tau_reaches_it():
    """u steps from 0 to 1 at 0.5 and tau = 0.2 + 0.1 t: t - tau = 0.9 t - 0.2 reaches the
    start at 2/9 (y leaves initial = -1 for u(0) = 0) and the step at 7/9; both are state
    events located to the root tolerance, with y on each side exactly the value there."""
    r = variable({"name": "tau", "type": "ramp", "params": {"slope": 0.1, "offset": 0.2}},
                 {"name": "u", "type": "piecewise_constant", "params": {"initial": 0.0, "times": [0.5],
                                                                         "values": [[1.0]]}},
                 t_final=1.5, max_step=0.1)
    assert r.complete, r.reason
    assert r.stats["events"]["state_events"] == 2, r.stats["events"]
    for tj, before, after in [(2 / 9, -1.0, 0.0), (7 / 9, 0.0, 1.0)]:
        at = np.abs(r.t - tj) < 1e-9
        assert r["d.y"][at & (r.event == 1)].tolist() == [before], (tj, r.t[at], r.event[at])
        assert r["d.y"][at & (r.event == 2)].tolist() == [after]
    t, y = r.t, r["d.y"]
    assert np.all(y[t < 2 / 9 - 1e-9] == -1.0)
    assert np.all(y[(t > 2 / 9 + 1e-9) & (t < 7 / 9 - 1e-9)] == 0.0)
    assert np.all(y[t > 7 / 9 + 1e-9] == 1.0)


def test_min_delay_caps_the_steps_and_is_checked_against_max_delay():
    """With min_delay the solver's steps stay within it (t - tau is always recorded);
    min_delay above max_delay is refused at its path."""
    r = variable({"name": "tau", "type": "constant", "params": {"value": 0.3}},
                 {"name": "u", "type": "sine", "params": {"omega": 3.0}}, max_step=0.0,
                 t_final=3.0, output_interval=0.5)
    capped = blocksim.loads(json.dumps({"name": "vd", "blocks": [
        {"name": "u", "type": "sine", "params": {"omega": 3.0}},
        {"name": "tau", "type": "constant", "params": {"value": 0.3}},
        {"name": "d", "type": "variable_delay", "params": {"min_delay": 0.25, "max_delay": 1.0}}],
        "connections": [{"from": "u.y", "to": "d.u"}, {"from": "tau.y", "to": "d.tau"}],
        "simulation": {"t_final": 3.0, "output_interval": 0.5}})).run()
    assert capped.complete and r.complete
    steps, free = capped.stats["stats"]["steps"], r.stats["stats"]["steps"]
    assert steps >= 3.0 / 0.25 > free, (steps, free)
    with pytest.raises(blocksim.DiagramError) as e:
        blocksim.loads(json.dumps({"name": "bad", "blocks": [
            {"name": "d", "type": "variable_delay", "params": {"min_delay": 2.0, "max_delay": 1.0}}]}))
    assert "/blocks/0/params/min_delay" in str(e.value) and "must not be above max_delay" in str(e.value)
