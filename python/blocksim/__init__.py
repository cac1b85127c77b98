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

from . import _core
from ._errors import DiagramError

__all__ = ["load", "loads", "Diagram", "Result", "DiagramError", "block_types"]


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


def block_types():
    """Every built-in block type with its ports and parameters, as ``blocksim blocks
    --json`` prints them (a list of dicts)."""
    return _json.loads(_core.block_types_json())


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
            compression=None, **settings):
        """Runs the diagram and returns its Result.

        ``t_final``, ``solver``, ``rtol`` and the other ``settings`` replace the diagram's
        simulation settings as the command line's options do (``atol``, ``t_start``, ``dt``,
        ``max_step``, ``initial_step``, ``max_steps``, ``output_interval``, ``state_limit``,
        ``jacobian``, ``linear_solver``). ``log`` is a list of signals to log instead of the
        diagram's ("plant.y", "law.u:10" for every 10th row). ``out`` also writes the results
        folder exactly as ``blocksim run --out`` does, in ``formats`` (default: the diagram's,
        else csv) with HDF5 ``compression``.

        A failing run does not raise: its Result has ``complete`` False, the ``reason``, and
        the rows up to the failure. Ctrl-C stops the run and raises KeyboardInterrupt; the
        exception's ``result`` attribute holds the rows computed.
        """
        del progress  # the progress line is the command line's; accepted for symmetry
        kw = dict(settings, t_final=t_final, solver=solver, rtol=rtol)
        core = self._core.run(kw, None if log is None else [str(s) for s in log], None if out is None else str(out),
                              list(formats or []), compression)
        result = Result(core)
        if core.interrupted:
            e = KeyboardInterrupt("blocksim run interrupted at t = %g" % result.stats.get("t_reached", float("nan")))
            e.result = result
            raise e
        return result

    def __repr__(self):
        return "<blocksim.Diagram %r (%s): %d states>" % (self.name, self.file, self.num_states)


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
