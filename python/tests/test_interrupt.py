"""Ctrl-C stops a run within a fraction of a second and keeps its rows."""
import os
import signal
import subprocess
import sys
import time

from conftest import FIG5

CHILD = r"""
import sys, time, blocksim
d = blocksim.load(sys.argv[1])
print("ready", flush=True)
t0 = time.monotonic()
try:
    d.run(t_final=1e5, max_step=1e-4, output_interval=0.01)  # about 40 min
except KeyboardInterrupt as e:
    r = e.result
    print("interrupted", len(r.t), r.complete, r.t[-1] > 0, r.stats["complete"], flush=True)
    print("after", time.monotonic(), flush=True)
    sys.exit(0)
print("finished", flush=True)
"""


def test_sigint_raises_keyboardinterrupt_with_the_rows():
    p = subprocess.Popen([sys.executable, "-c", CHILD, str(FIG5)], stdout=subprocess.PIPE, text=True,
                         env=dict(os.environ))
    try:
        assert p.stdout.readline().strip() == "ready"
        time.sleep(1.0)  # well inside the run
        sent = time.monotonic()
        p.send_signal(signal.SIGINT)
        out, _ = p.communicate(timeout=30)
    finally:
        p.kill()
        p.wait()
    lines = out.split("\n")
    words = lines[0].split()
    assert words[0] == "interrupted", out
    assert int(words[1]) > 0 and words[2] == "False" and words[3] == "True" and words[4] == "False"
    assert float(lines[1].split()[1]) - sent < 0.5  # both from CLOCK_MONOTONIC
    assert p.returncode == 0
