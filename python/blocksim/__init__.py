"""blocksim from Python: load a block diagram, run it, get its signals as numpy arrays.

>>> import blocksim
>>> d = blocksim.load("diagrams/fig5_nmpc_estimator49.json", set={"controller.L": 70})
>>> r = d.run(t_final=2.0)
>>> r.t.shape, r["plant.y"].shape            # doctest: +SKIP
((20093,), (20093, 2))

The diagram is loaded and checked by the same code as ``blocksim check`` and ``blocksim
run``: the same overrides (``set=`` is ``--set``), the same messages. Results arrays are
read-only views of the rows the run computed (no copy); they keep the run's memory alive.
"""

import json as _json
import pathlib as _pathlib

from . import _core
from ._errors import DiagramError, SimulationError

__all__ = ["load", "loads", "sweep", "Diagram", "Result", "LinearModel", "Block", "register", "DiagramError",
           "SimulationError", "block_types"]


def load(path, set=None, include_path=None):
    """Loads and checks the diagram file ``path``.

    ``set`` maps names to values as ``--set NAME=VALUE`` does (``{"controller.L": 70,
    "simulation.t_final": 2}``); ``include_path`` lists further folders subsystem files may
    come from. Raises DiagramError listing every problem with its JSON path.
    """
    return Diagram(_core.load(str(path), None, str(path), dict(set or {}), [str(p) for p in include_path or []]))


def loads(text, set=None, include_path=None, name="<text>"):
    """Loads and checks a diagram from its JSON text (relative paths in it, such as
    subsystem files, are relative to the current folder). See load()."""
    return Diagram(_core.load(None, str(text), name, dict(set or {}), [str(p) for p in include_path or []]))


class Block:
    """The base of blocks written in Python (the prototyping path; C++ blocks are far faster).

    A subclass lists its parameters with their defaults in the class attribute ``params``
    (a number, a list for a vector, a list of lists for a matrix, a string or a bool: the
    default fixes the type the diagram must give); ``__init__`` receives them as keyword
    arguments and declares the ports, states and zero crossings::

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

        blocksim.register("vdp_py", VanDerPol)

    ``output(t, x, u)`` returns the output's values (one array per output port, in the
    order declared, when there are several); ``derivatives(t, x, u)`` the state's
    derivatives; ``zero_crossings(t, x, u)`` the functions whose sign changes are events;
    with ``declare_modes``, ``update_modes(t, x, u, crossed, modes)`` sets the modes at the
    start and at each event, and the other methods read them as ``self.modes``.
    ``x`` and each ``u[i]`` (one per input port, in order) are read-only numpy views of the
    engine's memory, valid during the call only (copy what you keep). Each call holds the
    GIL; an exception ends the run (its Result's reason holds the traceback, the rows are
    kept). ``output`` is called once per output port per evaluation.
    """

    params = {}

    def __init__(self, **_ignored):
        self._inputs = []
        self._outputs = []
        self._x0 = []
        self._zero_crossings = []
        self._modes = []

    def declare_input(self, name, size, optional=False):
        """An input port of ``size`` elements (``optional``: zeros when unconnected)."""
        self._inputs.append((str(name), int(size), bool(optional)))
        return len(self._inputs) - 1

    def declare_output(self, name, size, feedthrough=True):
        """An output port; ``feedthrough`` False when output() does not read the inputs
        (a state's output: the loops through it are not algebraic)."""
        self._outputs.append((str(name), int(size), bool(feedthrough)))
        return len(self._outputs) - 1

    def declare_state(self, x0):
        """The continuous states and their initial values."""
        self._x0 = [float(v) for v in x0]

    def declare_zero_crossings(self, names):
        """One name per zero-crossing function (zero_crossings() returns their values)."""
        self._zero_crossings = [str(n) for n in names]

    def declare_modes(self, initial):
        """Discrete modes (whole numbers) and their initial values: update_modes() sets
        them at the start and at every event; output() and derivatives() read them as
        ``self.modes``."""
        self._modes = [int(m) for m in initial]
        self.modes = list(self._modes)

    def update_modes(self, t, x, u, crossed, modes):
        """At the start and at each event: ``crossed[i]`` is +1 / -1 when zero crossing i
        rose / fell through zero (else 0); return the new modes, or ``(modes, x)`` to reset
        the states too, or None for no change. The default keeps the modes."""
        return None

    def output(self, t, x, u):
        raise NotImplementedError("%s.output(t, x, u)" % type(self).__name__)

    def derivatives(self, t, x, u):
        raise NotImplementedError("%s.derivatives(t, x, u)" % type(self).__name__)

    def zero_crossings(self, t, x, u):
        raise NotImplementedError("%s.zero_crossings(t, x, u)" % type(self).__name__)


def register(name, cls, description=""):
    """Makes the Block subclass ``cls`` the block type ``name`` of every diagram loaded from
    Python afterwards (in this process). Its ``params`` become the type's parameters,
    checked as a built-in block's are."""
    if not (isinstance(cls, type) and issubclass(cls, Block)):
        raise TypeError("register(%r, ...): a subclass of blocksim.Block is needed, got %r" % (name, cls))
    _core.register_type(str(name), cls, dict(cls.params), str(description or (cls.__doc__ or "").strip()[:200]))


def block_types():
    """Every built-in block type with its ports and parameters, as ``blocksim blocks
    --json`` prints them (a list of dicts)."""
    return _json.loads(_core.block_types_json())


def sweep(diagram, grid=None, random=None, metrics=None, samples=None, seed=None, set=None, jobs=None, out=None,
          keep=None, formats=None, resume=False):
    """Runs a diagram over a grid and/or random values of its parameters, as ``blocksim
    sweep`` does, and returns the summary (one row per run) as a pandas DataFrame equal to
    the command line's ``summary.csv``.

    ``diagram`` is a Diagram loaded from a file (its ``set=`` values apply to every run) or a
    path. ``grid``, ``random`` and ``metrics`` take the spec file's forms:
    ``grid={"controller.L": [35, 70, 140]}`` (or texts: ``{"simulation.solver": ["bdf",
    "adams"]}``, a column of strings), ``random={"plant.m2": {"uniform": [5, 8]}}``,
    ``metrics={"e_max": {"kind": "max_abs", "signal": "tracking_error.y"}}``; ``set`` adds
    values for every run. ``out`` is the sweep's folder (summary.csv, summary.h5, sweep.json,
    and every run's folder with ``keep="signals"``); without it the sweep writes into a
    temporary folder that is removed. ``jobs`` runs at once (default: every core).
    Ctrl-C stops the sweep and raises KeyboardInterrupt whose ``summary`` holds the rows
    finished.
    """
    import os
    import shutil
    import tempfile

    import pandas as pd

    d = diagram if isinstance(diagram, Diagram) else load(diagram)
    spec = {"blocksim_sweep": 1}
    for key, value in (("grid", grid), ("random", random), ("metrics", metrics), ("samples", samples),
                       ("seed", seed), ("set", set), ("keep", keep), ("formats", formats)):
        if value is not None:
            spec[key] = value
    tmp = None
    if out is None:
        tmp = tempfile.mkdtemp(prefix="blocksim-sweep-")
        folder = os.path.join(tmp, "sweep")
    else:
        folder = str(out)
    try:
        outcome = _core.sweep(d._core, _json.dumps(spec), folder, int(jobs or 0), bool(resume))
        summary = os.path.join(folder, "summary.csv")
        df = pd.read_csv(summary, float_precision="round_trip", keep_default_na=False,
                         dtype={"failure": str}) if os.path.exists(summary) else pd.DataFrame()
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    df.attrs["sweep"] = outcome
    if outcome["interrupted"]:
        e = KeyboardInterrupt("blocksim sweep interrupted: %d of %d runs done" % (outcome["done"], outcome["runs"]))
        e.summary = df
        raise e
    return df


class Diagram:
    """A diagram loaded and checked, ready to run (any number of times)."""

    def __init__(self, core):
        self._core = core

    @property
    def file(self):
        """The file it was loaded from (or the name given to loads())."""
        return self._core.file

    @property
    def name(self):
        """The diagram's name."""
        return self._core.name

    @property
    def signals(self):
        """The signals a run logs ("block.port"; "controller/law.u" inside a subsystem)."""
        return list(self._core.signals)

    @property
    def num_states(self):
        """The number of continuous states."""
        return self._core.num_states

    def run(self, t_final=None, solver=None, rtol=None, log=None, out=None, progress=False, formats=None,
            compression=None, initial_state=None, **settings):
        """Runs the diagram and returns its Result.

        ``t_final``, ``solver``, ``rtol`` and the other ``settings`` replace the diagram's
        simulation settings as the command line's options do (``atol``, ``t_start``, ``dt``,
        ``max_step``, ``initial_step``, ``max_steps``, ``output_interval``, ``state_limit``,
        ``jacobian``, ``linear_solver``). ``log`` is a list of signals to log instead of the
        diagram's ("plant.y", "law.u:10" for every 10th row). ``out`` also writes the results
        folder exactly as ``blocksim run --out`` does, in ``formats`` (default: the diagram's,
        else csv) with HDF5 ``compression``. ``progress`` prints the command line's progress
        line on the process's standard error (a terminal's; a notebook does not show it).

        ``initial_state`` starts the run from a saved state instead of the blocks' initial
        states and modes: a Result (its ``final_state``), a results folder or a
        ``final_state.json`` file, or such a dict. The diagram's ``t_start`` stays; to continue
        a run, pass ``t_start=state["t"]`` too.

        A failing run does not raise: its Result has ``complete`` False, the ``reason``, and
        the rows up to the failure. Ctrl-C stops the run and raises KeyboardInterrupt; the
        exception's ``result`` attribute holds the rows computed.
        """
        kw = dict(settings, t_final=t_final, solver=solver, rtol=rtol)
        state_text, state_name = _saved_state_text(initial_state)
        core = self._core.run(kw, None if log is None else [str(s) for s in log], None if out is None else str(out),
                              list(formats or []), compression, bool(progress), state_text, state_name)
        result = Result(core)
        if core.interrupted:
            e = KeyboardInterrupt("blocksim run interrupted at t = %g" % result.stats.get("t_reached", float("nan")))
            e.result = result
            raise e
        return result

    def linearize(self, t=None, inputs=(), outputs=(), state=None, trim=False, **settings):
        """The linear model about a point of the run, as ``blocksim linearize`` makes it.

        The diagram runs to ``t`` (default t_start) with the given ``settings`` and is
        linearized there: ``dx/dt = A dx + B du, dy = C dx + D du`` with ``inputs`` and
        ``outputs`` signals ("plant.y", or one element "plant.y[1]"; an input is cut open
        where it is computed). ``state`` replaces the run's state at t; ``trim`` looks for
        the equilibrium near it first. Returns a LinearModel; raises SimulationError when
        the run does not reach t or the trim fails.
        """
        text, A, B, C, D, x = _core.linearize(self._core, settings, t, [str(s) for s in inputs],
                                              [str(s) for s in outputs], None if state is None else list(state),
                                              bool(trim))
        return LinearModel(_json.loads(text), A, B, C, D, x)

    def stiffness(self, times=None, reference=None, **settings):
        """The stiffness report of ``blocksim stiffness --json`` (a dict): the Jacobian's
        eigenvalues and stiffness ratio at ``times`` (default 2, 25, 50, 75 and 100 % of the
        run) along a ``reference`` run (default "bdf:rtol=1e-10,atol=1e-12")."""
        args = [self._core, settings, [float(t) for t in times or []]]
        if reference is not None:
            args.append(str(reference))
        return _json.loads(_core.stiffness(*args))

    def compare(self, solvers, reference=None, signals=None, inaccurate_above=0.1, **settings):
        """The solver comparison of ``blocksim compare`` (its compare.json, as a dict):
        each of ``solvers`` ("bdf:rtol=1e-6", "rk4:dt=1e-4", ...) against the ``reference``
        run (default: "bdf:rtol=1e-12,atol=1e-14", or rk4 at a tenth of the fastest sample
        time for a diagram with sample hits), its cost and its error on ``signals``."""
        text, interrupted = _core.compare(self._core, settings, [str(s) for s in solvers], reference,
                                          [str(s) for s in signals or []], float(inaccurate_above))
        report = _json.loads(text)
        if interrupted:
            e = KeyboardInterrupt("blocksim compare interrupted")
            e.report = report
            raise e
        return report

    def __repr__(self):
        return "<blocksim.Diagram %r (%s): %d states>" % (self.name, self.file, self.num_states)


class LinearModel:
    """A linear model ``dx/dt = A dx + B du, dy = C dx + D du`` about ``x`` at ``t``, with
    the names of its ``states``, ``inputs`` and ``outputs``; ``json`` is the command line's
    linearization.json. ``to_scipy()`` gives a scipy.signal.StateSpace."""

    def __init__(self, report, A, B, C, D, x):
        self.json = report
        self.A, self.B, self.C, self.D, self.x = A, B, C, D, x
        self.t = report["t"]
        self.states = list(report["states"])
        self.inputs = list(report["inputs"])
        self.outputs = list(report["outputs"])

    @property
    def poles(self):
        """The eigenvalues of A."""
        import numpy as np
        return np.linalg.eigvals(self.A) if self.A.size else np.zeros(0, dtype=complex)

    def to_scipy(self):
        """The model as a scipy.signal.StateSpace (continuous time)."""
        import scipy.signal
        return scipy.signal.StateSpace(self.A, self.B, self.C, self.D)

    def __repr__(self):
        return "<blocksim.LinearModel at t = %g: %d states, %d inputs, %d outputs>" % (
            self.t, len(self.states), len(self.inputs), len(self.outputs))


def _saved_state_text(state):
    """A saved state as JSON text and the name messages give it: from a Result, a dict, a
    results folder or a final_state.json file; (None, "") for none."""
    if state is None:
        return None, ""
    if isinstance(state, Result):
        return state._core.final_state_json, "initial_state="
    if isinstance(state, dict):
        return _json.dumps(state), "initial_state="
    path = _pathlib.Path(state)
    if path.is_dir():
        path = path / "final_state.json"
    try:
        return path.read_text(), str(path)
    except OSError as e:
        why = "cannot read the saved state %s: %s" % (path, e.strerror)
        raise DiagramError("initial_state=: " + why, [("initial_state=", why)]) from None


class Result:
    """The rows and statistics of one run.

    ``r.t`` is the time of every row; ``r["plant.y"]`` a signal's values, one row per time
    (2-D, rows x width, for a vector signal); both are read-only numpy views of the run's
    memory. A signal logged every K-th row is NaN in the rows between.
    """

    def __init__(self, core):
        self._core = core
        self._stats = None

    @property
    def t(self):
        """The times of the rows (a read-only view)."""
        return self._core.t

    def __getitem__(self, signal):
        return self._core.signal(signal)

    def __contains__(self, signal):
        return signal in self._core.signals

    @property
    def signals(self):
        """The logged signals' names."""
        return list(self._core.signals)

    @property
    def columns(self):
        """The names of the elements of the signals, as the CSV header has them ("plant.y[1]")."""
        return list(self._core.columns)

    @property
    def event(self):
        """Per row: 0 a sample, 1 the row just before an event, 2 the row just after it."""
        import numpy as np
        return np.asarray(self._core.event_kinds, dtype=np.int8)

    @property
    def complete(self):
        """Whether the run reached t_final."""
        return self._core.complete

    @property
    def reason(self):
        """Why the run stopped early ("" when complete)."""
        return self._core.reason

    @property
    def final_state(self):
        """Where the run ended, by block (a dict, final_state.json's content): "t",
        "complete" and "blocks" {name: {"type", "x", "modes"}}. Another run starts there with
        ``run(initial_state=result)``."""
        return _json.loads(self._core.final_state_json)

    @property
    def stats(self):
        """The content of stats.json (a dict): solver, settings, steps, events, timings."""
        if self._stats is None:
            self._stats = _json.loads(self._core.stats_json)
        return self._stats

    @property
    def events(self):
        """Events counted per block and kind: a list of dicts {"block", "kind", "count"}."""
        return [{"block": b, "kind": k, "count": c} for b, k, c in self._core.events]

    @property
    def values(self):
        """Every logged element, rows x columns (the CSV's columns after t and event; a
        read-only view)."""
        return self._core.values

    def to_pandas(self):
        """The rows as a pandas DataFrame indexed by t: the event column, then one column per
        signal element named as in the CSV header ("plant.y[0]"). The DataFrame copies."""
        import pandas as pd
        df = pd.DataFrame(self.values, columns=self.columns, index=pd.Index(self.t, name="t"), copy=True)
        df.insert(0, "event", self.event)
        return df

    def __repr__(self):
        return "<blocksim.Result %s, %d rows, %d signals>" % ("complete" if self.complete else "INCOMPLETE",
                                                             len(self.t), len(self.signals))
