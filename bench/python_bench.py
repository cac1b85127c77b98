#!/usr/bin/env python3
"""The Python package's costs, as ratios measured in one run (bench/README.md, "Python").

  PYTHONPATH=build/python python3 bench/python_bench.py build/blocksim [--quick]

1. Figure 5 loaded and run from Python into a results folder against `blocksim run` doing
   the same (a process: load, run, the folder), and a loaded diagram's run() with the rows
   kept in memory: median wall time of each.
2. Peak memory of a 50 s figure-5 run logged at 1e-4 s, kept as numpy arrays, against the
   arrays' own bytes (t, event, values), in a fresh process (VmHWM before and after).
3. One call of a block written in Python per right-hand-side evaluation: a first-order lag
   as a Python block against the same lag as the C++ state_space block, in microseconds per
   RHS evaluation (wall time / engine_rhs_evals).
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import blocksim

SRC = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIG5 = os.path.join(SRC, "diagrams", "fig5_nmpc_estimator49.json")


def median_time(reps, f):
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def section_run(exe, reps):
    d = blocksim.load(FIG5)
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "cli")
        cli = median_time(reps, lambda: subprocess.run([exe, "run", FIG5, "--out", out, "-q"], check=True))
        same = median_time(reps, lambda: blocksim.load(FIG5).run(out=os.path.join(tmp, "py")))
        py = median_time(reps, d.run)
    print("## 1. Figure 5: Python against `blocksim run` (median of %d)\n" % reps)
    print("| path | wall [s] | / blocksim run |\n|---|---|---|")
    print("| `blocksim run --out` (a process: load, run, the results folder) | %.4g | 1.00 |" % cli)
    print("| `blocksim.load(f).run(out=...)` (the same work in Python) | %.4g | %.2f |" % (same, same / cli))
    print("| `d.run()` of a loaded diagram (rows in memory, no files) | %.4g | %.2f |" % (py, py / cli))
    print("\nTarget: the same run from Python <= 1.05x the CLI's: %s (%.2f)\n" % (
        "MET" if same / cli <= 1.05 else "NOT MET", same / cli))


MEMORY_CHILD = r"""
import sys, blocksim
def hwm():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024
d = blocksim.load(sys.argv[1])
before = hwm()
r = d.run(t_final=float(sys.argv[2]), output_interval=1e-4)
after = hwm()
own = r.t.nbytes + r.values.nbytes + len(r.t)  # t, values, one byte of event kind per row
print(before, after, own, len(r.t))
"""


def section_memory(tf):
    p = subprocess.run([sys.executable, "-c", MEMORY_CHILD, FIG5, str(tf)], capture_output=True, text=True,
                       check=True)
    before, after, own, rows = map(int, p.stdout.split())
    grown = after - before
    print("## 2. Memory: a %g s figure-5 run at 1e-4 s (%d rows) kept as numpy arrays\n" % (tf, rows))
    print("| | MiB |\n|---|---|")
    print("| the arrays' own bytes (t, values, event) | %.1f |" % (own / 2**20))
    print("| peak memory grown by the run (VmHWM) | %.1f |" % (grown / 2**20))
    print("\nTarget: <= 1.1x the arrays' bytes: %s (%.2f)\n" % ("MET" if grown <= 1.1 * own else "NOT MET",
                                                              grown / own))


class Lag(blocksim.Block):
    params = {"tau": 0.1}

    def __init__(self, tau):
        super().__init__()
        self.a = -1.0 / tau
        self.b = 1.0 / tau
        self.declare_input("u", 1)
        self.declare_output("y", 1, feedthrough=False)
        self.declare_state([0.0])

    def output(self, t, x, u):
        return x

    def derivatives(self, t, x, u):
        return [self.a * x[0] + self.b * u[0][0]]


def lag_diagram(kind):
    if kind == "python":
        lag = {"name": "lag", "type": "bench_lag", "params": {"tau": 0.1}}
    else:
        lag = {"name": "lag", "type": "state_space", "params": {"A": [[-10.0]], "B": [[10.0]], "C": [[1.0]],
                                                                  "D": [[0.0]]}}
    return json.dumps({"name": "lag", "blocks": [{"name": "src", "type": "sine", "params": {"omega": 50.0}}, lag],
                       "connections": [{"from": "src.y", "to": "lag.u"}],
                       "simulation": {"t_final": 20, "solver": "rk4", "dt": 1e-3, "output_interval": 0.1},
                       "log": ["lag.y"]})


def section_python_block(reps):
    blocksim.register("bench_lag", Lag)
    rows = []
    for kind in ("c++", "python"):
        d = blocksim.loads(lag_diagram(kind))
        r = d.run()
        evals = r.stats["engine_rhs_evals"]
        t = median_time(reps, d.run)
        rows.append((kind, t, evals, t / evals * 1e6))
    print("## 3. One block written in Python, per right-hand-side evaluation (median of %d)\n" % reps)
    print("A first-order lag fed by a sine, rk4 at dt = 1e-3 s for 20 s: the C++ state_space block against the same "
          "lag as a Python block (derivatives() and output() each called per evaluation).\n")
    print("| lag | wall [s] | RHS evaluations | per evaluation [us] |\n|---|---|---|---|")
    for kind, t, evals, us in rows:
        print("| %s | %.4g | %d | %.3g |" % (kind, t, evals, us))
    print("\nA Python block costs %.3g us per evaluation more than the C++ one (%.0fx the C++ diagram's whole "
          "evaluation).\n" % (rows[1][3] - rows[0][3], rows[1][3] / rows[0][3]))


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    exe, quick = sys.argv[1], "--quick" in sys.argv
    print("# blocksim Python bench (%s)\n" % time.strftime("%Y-%m-%d"))
    section_run(exe, 3 if quick else 11)
    section_memory(10 if quick else 50)
    section_python_block(3 if quick else 7)


if __name__ == "__main__":
    main()
