#!/usr/bin/python3
"""Results files checked with the readers users have: h5py (HDF5), scipy.io.loadmat (MAT),
Python's own float parsing (CSV, correctly rounded). Every value of the HDF5 and MAT files
must equal the CSV's to the last bit; decimated signals must have exactly the rows the CSV
has values for; a run killed with SIGKILL must leave a readable CSV and HDF5 file holding
the rows flushed so far and saying it is incomplete; a file-size limit must end the run
with whole rows, readable files and the reason.

usage: results_readers_check.py BLOCKSIM_EXE SOURCE_DIR WORK_DIR
"""
import json
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import scipy.io

exe, src, work = sys.argv[1], sys.argv[2], sys.argv[3]
fig5 = os.path.join(src, "diagrams", "fig5_nmpc_estimator49.json")
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def read_csv(path, complete_lines_only=False):
    with open(path, "rb") as f:
        text = f.read().decode()
    lines = text.split("\n")
    header = lines[0].split(",")
    body = lines[1:]
    if body and body[-1] == "":
        body = body[:-1]
    elif complete_lines_only and body:
        body = body[:-1]  # a killed writer may leave half a line
    rows = [line.split(",") for line in body]
    for r in rows:
        assert len(r) == len(header), "row with %d cells, header has %d" % (len(r), len(header))
    cols = {}
    for i, name in enumerate(header):
        cols[name] = [float(r[i]) if r[i] != "" else None for r in rows]
    return header, cols


def run(*args):
    p = subprocess.run([exe, "run", fig5] + list(args), capture_output=True, text=True)
    check(p.returncode == 0, "blocksim run %s: rc %d: %s" % (" ".join(args), p.returncode, p.stderr))
    return p


def same_bits(a, b):
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


# 1. Every value, three formats, one run (1 s of figure 5 on the 1e-4 s grid: events included).
out = os.path.join(work, "all")
run("--out", out, "--t-final", "1", "--format", "csv,hdf5,mat", "-q")
header, csv = read_csv(os.path.join(out, "signals.csv"))
check(header[:2] == ["t", "event"], "CSV header starts with t,event: %s" % header[:2])
n = len(csv["t"])
check(n > 10000, "rows: %d" % n)
events = np.array(csv["event"])
check(set(np.unique(events)) <= {0.0, 1.0, 2.0}, "event column holds 0, 1, 2")
check(np.count_nonzero(events == 1) == np.count_nonzero(events == 2) >= 1, "events come as before/after pairs")
before = np.flatnonzero(events == 1)
check(np.all(np.array(csv["t"])[before] == np.array(csv["t"])[before + 1]), "an event's two rows share its time")
samples = np.array(csv["t"])[events == 0]
check(0.39 in samples and 0.59 in samples, "grid times are the decimal values (0.39, not 0.39000000000000001)")
check(all(float("%.4f" % t) == t for t in samples), "every grid time is its 4-digit decimal value")

with h5py.File(os.path.join(out, "signals.h5"), "r") as f:
    check(int(f.attrs["complete"]) == 1, "HDF5 complete = 1")
    check(same_bits(f["t"][:], csv["t"]), "HDF5 /t equals the CSV's t to the bit")
    check(np.array_equal(f["event"][:], events.astype(np.uint8)), "HDF5 /event equals the CSV")
    check(json.loads(f.attrs["stats"])["complete"] is True, "HDF5 stats attribute is stats.json")
    check(int(f.attrs["rows"]) == len(csv["t"]), "HDF5 rows attribute counts the rows")
    check(f.attrs["diagram_json"] == open(fig5).read(), "HDF5 diagram_json is the file as loaded")
    seen = 0

    def visit(name, obj):
        global seen
        if not isinstance(obj, h5py.Dataset):
            return
        cols = obj.attrs["columns"].split(",")
        check(obj.attrs["time"] == "/t", "%s samples on /t" % name)
        for c, col in enumerate(cols):
            check(same_bits(obj[:, c], csv[col]), "HDF5 %s column %d equals CSV %s to the bit" % (name, c, col))
            seen += 1

    f["signals"].visititems(visit)
    check(seen == len(header) - 2, "HDF5 holds every CSV column (%d of %d)" % (seen, len(header) - 2))

m = scipy.io.loadmat(os.path.join(out, "signals.mat"))
info = json.loads(str(m["blocksim_info"][0]))
check(info["complete"] is True, "MAT info complete")
check(same_bits(m["t"][:, 0], csv["t"]), "MAT t equals the CSV's t to the bit")
check(same_bits(m["event"][:, 0], events), "MAT event equals the CSV")
seen = 0
for var, meta in info["variables"].items():
    check(var.isidentifier() and len(var) <= 63, "MAT variable name %r is valid" % var)
    for c, col in enumerate(meta["columns"]):
        check(same_bits(m[var][:, c], csv[col]), "MAT %s column %d equals CSV %s to the bit" % (var, c, col))
        seen += 1
check(seen == len(header) - 2, "MAT holds every CSV column")

# 2. Decimation and selection: torques every row, the angles every 10th, events always.
out = os.path.join(work, "decimated")
run("--out", out, "--t-final", "1", "--format", "csv,hdf5,mat", "-q",
    "--log", "plant.y", "--log", "controller/law.u:1", "--every", "10")
header, csv = read_csv(os.path.join(out, "signals.csv"))
check(header == ["t", "event", "plant.y[0]", "plant.y[1]", "controller/law.u[0]", "controller/law.u[1]"],
      "--log picks the columns: %s" % header)
t = np.array(csv["t"])
has_y = np.array([v is not None for v in csv["plant.y[0]"]])
check(all(v is not None for v in csv["controller/law.u[0]"]), "every-row signal has every row")
check(0.09 * len(t) < has_y.sum() < 0.12 * len(t), "plant.y in about a tenth of the rows (%d of %d)" % (has_y.sum(), len(t)))
check(np.all(has_y[np.array(csv["event"]) != 0]), "decimated signals are in every event row")
with h5py.File(os.path.join(out, "signals.h5"), "r") as f:
    y = f["signals/plant.y"]
    check(y.attrs["time"] == "/t_every_10", "decimated signal's time vector: %s" % y.attrs["time"])
    check(same_bits(f["t_every_10"][:], t[has_y]), "HDF5 t_every_10 = the CSV rows plant.y has")
    check(same_bits(y[:, 0], np.array(csv["plant.y[0]"], dtype=object)[has_y].astype(float)), "HDF5 plant.y = CSV")
    check(f["signals/controller/law.u"].attrs["time"] == "/t", "every-row signal on /t")
m = scipy.io.loadmat(os.path.join(out, "signals.mat"))
check(same_bits(m["t_every_10"][:, 0], t[has_y]), "MAT t_every_10 = the CSV rows plant.y has")
check(m["plant_y"].shape == (has_y.sum(), 2), "MAT plant_y shape %s" % (m["plant_y"].shape,))

# 3. SIGKILL: a long run killed after a few seconds leaves readable, marked files. 10 000 s at
# rtol 1e-9 takes about 7 s with the optimised SUNDIALS (5 000 s at the default rtol ended
# before the kill).
out = os.path.join(work, "killed")
p = subprocess.Popen([exe, "run", fig5, "--out", out, "--t-final", "10000", "--rtol", "1e-9", "--output-interval", "0.1",
                      "--format", "csv,hdf5", "-q"],
                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
# Killed once its CSV holds 1000 rows and two of the HDF5 file's once-a-second flushes have
# passed since (not after a fixed time: under the sanitizers a run is several times slower).
csv_path = os.path.join(out, "signals.csv")
deadline = time.monotonic() + 240
while time.monotonic() < deadline and p.poll() is None:
    try:
        with open(csv_path, "rb") as f:
            if f.read().count(b"\n") > 1100:
                break
    except FileNotFoundError:
        pass
    time.sleep(0.1)
time.sleep(2.5)
p.send_signal(signal.SIGKILL)
p.wait()
stats = json.load(open(os.path.join(out, "stats.json")))
check(stats["complete"] is False and stats.get("running") is True, "stats.json of a killed run says incomplete")
header, csv = read_csv(os.path.join(out, "signals.csv"), complete_lines_only=True)
check(len(csv["t"]) > 1000, "the killed run's CSV holds its rows (%d)" % len(csv["t"]))
with h5py.File(os.path.join(out, "signals.h5"), "r") as f:
    check(int(f.attrs["complete"]) == 0, "the killed run's HDF5 file says complete = 0")
    check(json.loads(f.attrs["stats"]).get("running") is True, "the killed run's HDF5 stats attribute says running")
    rows = f["t"].shape[0]
    check(rows > 1000, "the killed run's HDF5 file holds the rows up to its last flush (%d)" % rows)
    k = min(rows, len(csv["t"]))
    check(same_bits(f["t"][:k], csv["t"][:k]), "the killed run's HDF5 rows equal its CSV rows")
    check(same_bits(f["signals/plant.y"][:k, 0], csv["plant.y[0]"][:k]), "the killed run's HDF5 values equal the CSV")

# 4. A file-size limit (ulimit -f; a full disk fails the same way): the run ends saying which
# file failed and how many rows it keeps; the CSV holds exactly those rows, whole, each equal
# to the unlimited run's; the files stats.json lists open in their readers, and hold at least
# those rows; stats.json says incomplete, with the reason, not "running".
import re
import resource


def limited(kib):
    return lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (kib * 1024, kib * 1024))


full = os.path.join(work, "unlimited")
run("--out", full, "--format", "csv", "--t-final", "1", "-q")
_, whole = read_csv(os.path.join(full, "signals.csv"))
# HDF5 (1.10.8) leaks about 1 KB of a file whose close failed, inside the library: under
# LeakSanitizer (the sanitizer suite) these runs suppress leaks whose stack is in libhdf5.
env = dict(os.environ)
if "ASAN_OPTIONS" in env:
    supp = os.path.join(work, "lsan_hdf5_failed_close.supp")
    with open(supp, "w") as f:
        f.write("leak:libhdf5_serial.so\n")
    env["LSAN_OPTIONS"] = "suppressions=" + supp
for kib in (200, 1000):
    out = os.path.join(work, "limit%d" % kib)
    p = subprocess.run([exe, "run", fig5, "--out", out, "--t-final", "1", "--format", "csv,hdf5,mat"],
                       capture_output=True, text=True, preexec_fn=limited(kib), env=env)
    check(p.returncode == 1, "limit %d KiB: exit code 1, got %d (%s)" % (kib, p.returncode, p.stderr[-300:]))
    m = re.search(r"cannot write \S*signals\.csv: File too large .*it keeps its first (\d+) rows", p.stderr)
    check(m is not None, "limit %d KiB: the message names the file and its rows: %r" % (kib, p.stderr[-400:]))
    kept = int(m.group(1)) if m else -1
    with open(os.path.join(out, "signals.csv"), "rb") as f:
        check(f.read().endswith(b"\n"), "limit %d KiB: the CSV ends with a whole row" % kib)
    header, csv = read_csv(os.path.join(out, "signals.csv"))  # asserts every row is whole
    check(len(csv["t"]) == kept, "limit %d KiB: the CSV holds the %d rows said (%d)" % (kib, kept, len(csv["t"])))
    check(same_bits(csv["t"], whole["t"][:kept]) and same_bits(csv["plant.y[0]"], whole["plant.y[0]"][:kept]),
          "limit %d KiB: the kept rows are the unlimited run's" % kib)
    stats = json.load(open(os.path.join(out, "stats.json")))
    check(stats["complete"] is False and "running" not in stats and "File too large" in stats["reason"],
          "limit %d KiB: stats.json says why: %r" % (kib, stats.get("reason")))
    for f in stats["files"]:
        check(os.path.exists(os.path.join(out, f)), "limit %d KiB: %s is listed and there" % (kib, f))
    if "signals.h5" in stats["files"]:
        with h5py.File(os.path.join(out, "signals.h5"), "r") as f:
            check(f["t"].shape[0] >= kept, "limit %d KiB: the HDF5 file holds the CSV's rows" % kib)
    if "signals.mat" in stats["files"]:
        mat = scipy.io.loadmat(os.path.join(out, "signals.mat"))
        check(mat["t"].shape[0] >= kept, "limit %d KiB: the MAT file holds the CSV's rows" % kib)
    for f in ("signals.h5", "signals.mat"):
        if f not in stats["files"]:
            check(not os.path.exists(os.path.join(out, f)) and f in stats["reason"],
                  "limit %d KiB: %s, unreadable, is removed and said" % (kib, f))

# blocksim linearize --format mat,hdf5: the same A, B, C, D, x and names as its JSON.
lin = os.path.join(work, "linearize")
p = subprocess.run([exe, "linearize", fig5, "--at", "2", "--inputs", "disturbance.y", "--outputs",
                    "tracking_error.y", "--format", "mat,hdf5", "--out", lin], capture_output=True, text=True)
check(p.returncode == 0, "linearize --format mat,hdf5 runs: " + p.stderr)
if p.returncode == 0:
    with open(os.path.join(lin, "linearization.json")) as f:
        j = json.load(f)
    m = scipy.io.loadmat(os.path.join(lin, "linearization.mat"))
    with h5py.File(os.path.join(lin, "linearization.h5"), "r") as h:
        for k in "ABCD":
            want = np.array(j[k], dtype=float)
            check(m[k].shape == want.shape and same_bits(m[k].ravel(), want.ravel()), "MAT %s equals the JSON's" % k)
            check(h[k].shape == want.shape and same_bits(h[k][()].ravel(), want.ravel()), "HDF5 %s equals the JSON's" % k)
        check(same_bits(m["x"].ravel(), np.array(j["x"])), "MAT x equals the JSON's")
        check(same_bits(h["x"][()].ravel(), np.array(j["x"])), "HDF5 x equals the JSON's")
        check(float(h.attrs["t"]) == 2.0 and float(m["t"][0, 0]) == 2.0, "both files hold t = 2")
        for k in ("states", "inputs", "outputs"):
            check([s.rstrip() for s in m[k]] == j[k], "MAT %s are the JSON's names" % k)
            check([s.decode() for s in h[k][()]] == j[k], "HDF5 %s are the JSON's names" % k)

if failures:
    print("%d check(s) failed" % len(failures))
    sys.exit(1)
print("all reader checks passed")
