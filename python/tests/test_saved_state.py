"""Saved states: every run's final_state.json, `run --initial-state` and `run --continue`
(a continued run equals the one-shot run bit for bit with fixed steps, to the solver's
tolerance with BDF), and bad saved states named."""
import json

import h5py
import numpy as np
import pandas as pd
import pytest

from conftest import SOURCE, FIG5, cli

SAMPLED = SOURCE / "diagrams" / "fig5_sampled_estimator49.json"


def rows_from(folder, t):
    """A run's rows from t on, the values after each event (rows just before one dropped)."""
    s = pd.read_csv(folder / "signals.csv", float_precision="round_trip")
    return s[(s.t >= t) & (s.event != 1)].reset_index(drop=True)


def state(folder):
    return json.loads((folder / "final_state.json").read_text())


def test_the_final_state_is_the_last_row(exe, tmp_path):
    cli(exe, "run", FIG5, "-o", tmp_path / "r", "-f", "csv,hdf5", "--t-final", "0.5", "-q")
    s = state(tmp_path / "r")
    assert s["blocksim_state"] == 1 and s["complete"] is True and s["t"] == 0.5
    last = pd.read_csv(tmp_path / "r" / "signals.csv", float_precision="round_trip").iloc[-1]
    x = s["blocks"]["plant"]["x"]  # two_link_arm: q then qd
    assert x == [last["plant.y[0]"], last["plant.y[1]"], last["plant.qd[0]"], last["plant.qd[1]"]]
    assert s["blocks"]["plant"]["type"] == "two_link_arm"
    assert s["blocks"]["controller/observer"]["x"] == [last["controller/observer.xh[%d]" % i] for i in range(4)]
    assert len(s["blocks"]["controller/saturation"]["modes"]) == 2  # modes of a block without states
    with h5py.File(tmp_path / "r" / "signals.h5") as f:
        assert json.loads(f.attrs["final_state"]) == s
    manifest = (tmp_path / "r" / ".blocksim-manifest").read_text().split()
    assert "final_state.json" in manifest


# Bit for bit where the split is a sample hit: the sampled loop's steps restart at every
# controller hit (1e-4 s), in the one-shot run as in the two halves.
@pytest.mark.parametrize("solver", ["rk4", "euler"])
def test_a_continued_fixed_step_run_is_the_one_shot_run_bit_for_bit(exe, tmp_path, solver):
    opts = ["--solver", solver, "--dt", "1e-4", "--output-interval", "0.01", "-q"]
    cli(exe, "run", SAMPLED, "-o", tmp_path / "one", "--t-final", "0.8", *opts)
    cli(exe, "run", SAMPLED, "-o", tmp_path / "a", "--t-final", "0.3", *opts)
    cli(exe, "run", SAMPLED, "-o", tmp_path / "b", "--continue", tmp_path / "a", "--t-final", "0.8", *opts)
    one, b = rows_from(tmp_path / "one", 0.3), rows_from(tmp_path / "b", 0.3)
    assert len(one) == len(b) == 51
    assert np.array_equal(one.t.values, b.t.values)
    assert np.array_equal(one.iloc[:, 2:].values, b.iloc[:, 2:].values)
    assert state(tmp_path / "one")["blocks"] == state(tmp_path / "b")["blocks"]


# Without a sample hit at the split the one-shot run steps through it; its steps lie on one
# grid from t = 0 (a step after an event is short, to the next grid point), which the saved
# state carries, so the continued run steps where the one-shot run did. The splits: grid
# times whose k dt is the decimal the user gives, rounds above it and rounds below it.
@pytest.mark.parametrize("dt,k,split,side", [("1e-4", 3000, "0.3", 0), ("1e-4", 3500, "0.35", 1),
                                             ("3e-4", 1100, "0.33", -1)])
def test_a_continued_continuous_rk4_run_is_the_one_shot_run_bit_for_bit(exe, tmp_path, dt, k, split, side):
    assert np.sign(k * float(dt) - float(split)) == side
    opts = ["--solver", "rk4", "--dt", dt, "--output-interval", "0.01", "-q"]
    cli(exe, "run", FIG5, "-o", tmp_path / "one", "--t-final", "1", *opts)
    cli(exe, "run", FIG5, "-o", tmp_path / "a", "--t-final", split, *opts)
    assert state(tmp_path / "a")["step_grid"] == {"origin": 0, "dt": float(dt)}
    cli(exe, "run", FIG5, "-o", tmp_path / "b", "--continue", tmp_path / "a", "--t-final", "1", *opts)
    assert state(tmp_path / "one")["blocks"] == state(tmp_path / "b")["blocks"]
    one, b = rows_from(tmp_path / "one", float(split)), rows_from(tmp_path / "b", float(split))
    assert len(one) == len(b) and np.array_equal(one.iloc[:, 2:].values, b.iloc[:, 2:].values)


def test_a_split_between_grid_points_is_the_one_shot_run_to_rounding(exe, tmp_path):
    """A split between grid points ends the first run with a short step the one-shot run
    does not take: the halves equal it to rounding, amplified by the high-gain loop."""
    opts = ["--solver", "rk4", "--dt", "1e-4", "--output-interval", "0.01", "-q"]
    cli(exe, "run", FIG5, "-o", tmp_path / "one", "--t-final", "0.8", *opts)
    cli(exe, "run", FIG5, "-o", tmp_path / "a", "--t-final", "0.30004", *opts)
    cli(exe, "run", FIG5, "-o", tmp_path / "b", "--continue", tmp_path / "a", "--t-final", "0.8", *opts)
    one, b = state(tmp_path / "one")["blocks"], state(tmp_path / "b")["blocks"]
    assert one != b
    for name in ["plant", "controller/observer", "controller/estimator"]:
        x1, x2 = np.array(one[name]["x"]), np.array(b[name]["x"])
        assert np.max(np.abs(x1 - x2)) <= 1e-6 * (1 + np.max(np.abs(x1))), name


def test_a_continued_bdf_run_is_the_one_shot_run_to_tolerance(exe, tmp_path):
    opts = ["--solver", "bdf", "--rtol", "1e-9", "--atol", "1e-11", "--output-interval", "0.01", "-q"]
    cli(exe, "run", FIG5, "-o", tmp_path / "one", "--t-final", "1.5", *opts)
    cli(exe, "run", FIG5, "-o", tmp_path / "a", "--t-final", "0.37", *opts)
    cli(exe, "run", FIG5, "-o", tmp_path / "b", "--continue", tmp_path / "a", "--t-final", "1.5", *opts)
    one, b = state(tmp_path / "one")["blocks"], state(tmp_path / "b")["blocks"]
    for name in ["plant", "controller/observer", "controller/estimator"]:
        x1, x2 = np.array(one[name]["x"]), np.array(b[name]["x"])
        assert np.max(np.abs(x1 - x2)) <= 1e-6 * (1 + np.max(np.abs(x1))), name
    # BDF restarts at 0.37 (order 1, a new step size): the same to tolerance, not the same.
    assert one["plant"]["x"] != b["plant"]["x"]


def test_initial_state_starts_there_at_the_diagrams_t_start(exe, tmp_path):
    cli(exe, "run", FIG5, "-o", tmp_path / "a", "--t-final", "0.4", "-q")
    cli(exe, "run", FIG5, "-o", tmp_path / "b", "--initial-state", tmp_path / "a" / "final_state.json",
        "--t-final", "0.1", "-q")
    first = pd.read_csv(tmp_path / "b" / "signals.csv", float_precision="round_trip").iloc[0]
    x = state(tmp_path / "a")["blocks"]["plant"]["x"]
    assert first["t"] == 0 and [first["plant.y[0]"], first["plant.y[1]"]] == x[:2]
    # From the folder too, the same run.
    cli(exe, "run", FIG5, "-o", tmp_path / "c", "--initial-state", tmp_path / "a", "--t-final", "0.1", "-q")
    assert (tmp_path / "b" / "signals.csv").read_text() == (tmp_path / "c" / "signals.csv").read_text()


def edited(tmp_path, edit):
    s = state(tmp_path / "a")
    edit(s)
    (tmp_path / "s.json").write_text(json.dumps(s))
    return tmp_path / "s.json"


@pytest.mark.parametrize("edit,message", [
    (lambda s: s["blocks"].pop("plant"), '/blocks: has no state for block "plant" (two_link_arm, 4 states, 0 modes)'),
    (lambda s: s["blocks"]["plant"]["x"].pop(), '/blocks/plant/x: has 3 values, block "plant" has 4 states'),
    (lambda s: s["blocks"]["plant"].update(type="rigid_arm"), '/blocks/plant/type: is "rigid_arm", block "plant" is a'),
    (lambda s: s["blocks"].update(ghost={"x": [1.0]}), '/blocks/ghost: block "ghost" is not in the diagram'),
    (lambda s: s["blocks"]["controller/saturation"].update(modes=[0.5, 1]),
     "/blocks/controller~1saturation/modes/0: must be an integer"),
    (lambda s: s["blocks"]["plant"]["x"].__setitem__(1, "a"), "/blocks/plant/x/1: must be a finite number"),
    (lambda s: s.pop("blocksim_state"), "not a saved state"),
    (lambda s: s.update(step_grid={"origin": 0, "dt": 0}), '/step_grid: must be {"origin": t, "dt": step > 0}'),
])
def test_bad_saved_states_are_named(exe, tmp_path, edit, message):
    cli(exe, "run", FIG5, "-o", tmp_path / "a", "--t-final", "0.05", "-q")
    p = cli(exe, "run", FIG5, "-o", tmp_path / "b", "--initial-state", edited(tmp_path, edit), check=False)
    assert p.returncode != 0 and message in p.stderr, p.stderr
    assert str(tmp_path / "s.json") in p.stderr


def test_continue_checks_what_it_continues(exe, tmp_path):
    cli(exe, "run", FIG5, "-o", tmp_path / "a", "--t-final", "0.05", "-q")
    for args, message in [
        ([], "--continue needs --t-final"),
        (["--t-final", "0.05"], "--t-final 0.05 is not after the saved state's t = 0.05"),
        (["--t-final", "1", "-o", tmp_path / "a"], "would replace the results it continues"),
        (["--t-final", "1", "--t-start", "0"], "drop --t-start"),
        (["--t-final", "1", "--initial-state", tmp_path / "a"], "give one"),
    ]:
        p = cli(exe, "run", FIG5, "--continue", tmp_path / "a", *args, check=False)
        assert p.returncode != 0 and message in p.stderr, (args, p.stderr)
    # A run that stopped early is no start for --continue (it is for --initial-state).
    p = cli(exe, "run", FIG5, "-o", tmp_path / "s", "--max-steps", "50", check=False)
    assert p.returncode != 0 and state(tmp_path / "s")["complete"] is False
    p = cli(exe, "run", FIG5, "--continue", tmp_path / "s", "--t-final", "1", "-o", tmp_path / "c", check=False)
    assert p.returncode != 0 and "/complete: the run it was saved from did not complete" in p.stderr, p.stderr


def test_python_runs_start_from_a_result_a_folder_or_a_dict(tmp_path):
    import blocksim
    d = blocksim.load(SAMPLED)
    opts = dict(solver="rk4", dt=1e-4, output_interval=0.01)
    one = d.run(t_final=0.6, **opts)
    first = d.run(t_final=0.3, out=tmp_path / "a", **opts)
    s = first.final_state
    assert s["t"] == 0.3 and s["complete"] and s == state(tmp_path / "a")
    for start in [first, tmp_path / "a", tmp_path / "a" / "final_state.json", s]:
        second = d.run(t_final=0.6, t_start=s["t"], initial_state=start, **opts)
        assert second.complete, second.reason
        rows = (one.t >= 0.3) & (one.event != 1)
        assert np.array_equal(second.values[second.event != 1], one.values[rows])
    bad = dict(s, blocks=dict(s["blocks"], plant={"x": [0.0]}))
    with pytest.raises(blocksim.DiagramError) as e:
        d.run(initial_state=bad)
    assert e.value.problems[0] == ("/blocks/plant/x", 'has 1 values, block "plant" has 4 states'), e.value.problems
    with pytest.raises(blocksim.DiagramError, match="cannot read the saved state"):
        d.run(initial_state=tmp_path / "nothing")
