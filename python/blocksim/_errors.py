"""The exceptions of blocksim (kept in a module of their own so the C++ core can raise them)."""


class DiagramError(ValueError):
    """A diagram (or a setting given with it) is bad input.

    ``str(e)`` is the message the command line prints; ``e.problems`` lists every problem
    found as ``(where, message)`` pairs, ``where`` being the JSON path in the file
    (``"/blocks/3/params/K1"``), the name of a ``set=`` entry or of a keyword (``"rtol="``).
    """

    def __init__(self, message, problems=()):
        super().__init__(message.rstrip())
        self.problems = [tuple(p) for p in problems]


class SimulationError(RuntimeError):
    """An analysis could not run the diagram to where it needed (a solver failure, a trim
    that did not converge). A plain run does not raise it: its Result says why it stopped."""
