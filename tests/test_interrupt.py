"""Long work can be interrupted (docs/limits.md): the core asks Python's
signal handlers between blocks of work, so Ctrl-C stops a long call with
KeyboardInterrupt. Each case runs in its own process; a SIGINT arrives one
second in, and the call, which would run for half a minute or more, must
stop within seconds.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

SCRIPT = """
import signal, time
import numpy as np, bsolid
from bsolid import shapes
# degree 8 in every direction: the general kernels, about 1e-5 s a point here
s = shapes.box().elevate_degree(u=7, v=7, w=7)
{setup}
signal.signal(signal.SIGALRM, lambda *a: signal.raise_signal(signal.SIGINT))
signal.setitimer(signal.ITIMER_REAL, 1.0)
t = time.monotonic()
try:
    {call}
    print("finished", time.monotonic() - t)
except KeyboardInterrupt:
    print("interrupted", time.monotonic() - t)
"""

# uninterrupted, measured here on an idle machine: evaluate 35 s, jacobian
# 33 s, invert about 80 s, the grid 180 s; without the hook, Python would see
# the SIGINT only when the call returns
CASES = {
    "evaluate": ("x = np.random.default_rng(0).uniform(0, 1, (40_000_000, 3))", "s.evaluate(x)"),
    "jacobian": ("x = np.random.default_rng(0).uniform(0, 1, (20_000_000, 3))", "s.jacobian(x)"),
    # 2e7 points to invert on the torus (about 4 us a point here)
    "invert": (
        "s = shapes.torus(); x = s.evaluate(np.random.default_rng(0).uniform(0, 1, (20_000_000, 3)))",
        "s.invert(x)",
    ),
    # a rational solid of degree (7, 8, 8): a second derivative on 300^3 points takes minutes
    "evaluate_grid": (
        "s = shapes.torus().elevate_degree(u=6, v=6, w=6); g = np.linspace(0, 1, 300)",
        "s.evaluate_grid(g, g, g, deriv=(2, 2, 2))",
    ),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_ctrl_c_stops_long_calls(name):
    setup, call = CASES[name]
    code = SCRIPT.format(setup=setup, call=call)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    word, seconds = r.stdout.split()
    assert word == "interrupted", r.stdout
    # a block takes about 0.1 s here: stopping within 5 s of the signal
    # (at 1 s) holds on a loaded machine, and fails without the hook
    assert float(seconds) < 6, r.stdout
