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
