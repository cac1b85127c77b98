"""A sweep's files read by the readers users have: summary.h5 with h5py (Debian's
python3-h5py) against summary.csv read with Python's csv module, every value to the last
bit, a text axis's values as strings in both; a sweep killed with SIGKILL leaves a summary.csv whose complete rows are readable and
that --resume completes to the same bytes as an uninterrupted sweep.

usage: sweep_readers_check.py BLOCKSIM SOURCE_DIR WORK_DIR
"""
import csv
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np

exe, src, work = sys.argv[1], os.path.abspath(sys.argv[2]), sys.argv[3]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def sweep(*args, **kw):
    return subprocess.run([exe, "sweep", *args], capture_output=True, text=True, **kw)


spec = {
    "diagram": os.path.join(src, "diagrams", "fig7_mismatch_estimator49.json"),
    "set": {"simulation.output_interval": 0.001, "simulation.t_final": 1.0},
    "grid": [{"name": "L", "param": "controller.L", "values": [35, 70]},
             {"name": "Fc", "param": "plant.Fc", "values": [0, 5]},
             {"name": "solver, method", "param": "simulation.solver", "values": ["bdf", "adams"]}],
    "random": [{"name": "payload", "uniform": [0, 3],
                "set": {"plant.m2": {"offset": 5, "scale": 1}}}],
    "samples": 2, "seed": 5,
    "metrics": [{"name": "e_max", "kind": "max_abs", "signal": "tracking_error.y"},
                {"name": "settle", "kind": "settling_time", "signal": "tracking_error.y[0]", "band": 1e-12}],
}
# one run whose value the plant refuses: a failure row with a reason (a string in HDF5)
spec["grid"][1]["values"].append(-1)
with open(os.path.join(work, "spec.json"), "w") as f:
    json.dump(spec, f)

out = os.path.join(work, "a")
r = sweep("--spec", os.path.join(work, "spec.json"), "-o", out, "-q", "-j", "2")
check(r.returncode == 0, "sweep ran: " + r.stderr)

with open(os.path.join(out, "summary.csv"), newline="") as f:
    rows = list(csv.reader(f))
header, body = rows[0], rows[1:]
check(len(body) == 2 * 3 * 2 * 2, "24 rows, got %d" % len(body))
with h5py.File(os.path.join(out, "summary.h5"), "r") as h:
    names = [n.decode() if isinstance(n, bytes) else n for n in h["columns"][()]]
    check(names == header, "columns dataset equals the CSV header")
    for c, name in enumerate(header):
        ds = h[name.replace("/", "|")][()]
        check(len(ds) == len(body), name + ": one value per row")
        for i, row in enumerate(body):
            text = row[c]
            v = ds[i]
            if name in ("failure", "solver, method"):
                check(ds.dtype.kind == "O", name + ": a string dataset")
                v = v.decode() if isinstance(v, bytes) else v
                check(v == text, "%s of run %d: %r vs %r" % (name, i, v, text))
            elif ds.dtype.kind == "i":
                check(text == "" and v == 0 or int(text) == v, "%s of run %d: %s vs %s" % (name, i, v, text))
            elif text == "":
                check(math.isnan(v), "%s of run %d: empty in the CSV, NaN in HDF5" % (name, i))
            else:
                check(np.float64(text).tobytes() == np.float64(v).tobytes(),
                      "%s of run %d: %r vs %r (bits)" % (name, i, v, text))
fail = [row for row in body if row[header.index("success")] == "0"]
solvers = [row[header.index("solver, method")] for row in body]
check(solvers == ["bdf", "bdf", "adams", "adams"] * 6,
      "the text axis varies fastest (two samples each), its values as written: %r" % solvers)
steps = header.index("steps")
check(all(body[i][steps] != body[i + 2][steps] for i in range(24) if i % 4 < 2 and body[i][steps]),
      "each run used its own solver (BDF and Adams take different steps)")
check(len(fail) == 8 and all("Fc" in row[header.index("failure")] for row in fail),
      "the runs with Fc = -1 failed, saying why: %r" % [row[header.index("failure")] for row in fail])

# SIGKILL in the middle of a longer sweep, then --resume: the same bytes as a whole sweep.
long_spec = dict(spec)
long_spec["grid"] = [{"name": "L", "param": "controller.L", "values": {"from": 30, "to": 150, "num": 120}}]
long_spec["random"] = []
long_spec.pop("samples")
long_spec["set"] = {"simulation.output_interval": 0.001, "simulation.t_final": 3.0}
with open(os.path.join(work, "long.json"), "w") as f:
    json.dump(long_spec, f)
whole = os.path.join(work, "whole")
check(sweep("--spec", os.path.join(work, "long.json"), "-o", whole, "-q").returncode == 0, "whole sweep")
killed = os.path.join(work, "killed")
p = subprocess.Popen([exe, "sweep", "--spec", os.path.join(work, "long.json"), "-o", killed, "-q", "-j", "1"])
deadline = time.time() + 60
while time.time() < deadline:
    try:
        with open(os.path.join(killed, "summary.csv")) as f:
            if sum(1 for _ in f) > 5:
                break
    except OSError:
        pass
    time.sleep(0.01)
p.send_signal(signal.SIGKILL)
p.wait()
with open(os.path.join(killed, "summary.csv"), newline="") as f:
    part = list(csv.reader(f))
check(0 < len(part) - 1 < 120, "the killed sweep kept some rows (%d)" % (len(part) - 1))
check(all(len(row) == len(part[0]) for row in part[1:]), "every kept row is whole")
check(json.load(open(os.path.join(killed, "sweep.json")))["complete"] is False, "sweep.json says incomplete")
r = sweep("--spec", os.path.join(work, "long.json"), "-o", killed, "-q", "--resume")
check(r.returncode == 0, "resume: " + r.stderr)
check(open(os.path.join(killed, "summary.csv"), "rb").read() == open(os.path.join(whole, "summary.csv"), "rb").read(),
      "resumed summary equals the whole sweep's")

if failures:
    print("%d check(s) failed" % len(failures))
    sys.exit(1)
print("sweep files: every check passed")
