"""Helpers for launch-free node tests: nodes built in-process and spun by an executor.

The fixtures built on them (``ros_context``, ``ros_domain_id``) are in
:mod:`bogie_common.pytest_plugin`.
"""
import itertools
import json
import os
import subprocess
import sys
import time

# Fast DDS accepts domain ids 0..232; keep clear of 0 (the default a user's live
# graph runs on). A per-process offset separates concurrent test processes.
_DOMAIN_FIRST, _DOMAIN_LAST = 1, 232
_domain_counter = itertools.count(os.getpid() * 7)

# The longest wait for a graph's first results: on a cold start (CI's clean clone, nothing
# compiled) the nodes compile their numba kernels first, a minute or more on a loaded
# 2-core machine. A wait ends as soon as its condition holds, so the bound costs nothing.
COLD_START_S = 300.0


def next_domain_id() -> int:
    """A domain id in [1, 232] not handed out before in this process (cycling after 232)."""
    span = _DOMAIN_LAST - _DOMAIN_FIRST + 1
    return _DOMAIN_FIRST + next(_domain_counter) % span


def spin_until(executor, condition, timeout_s: float = 20.0) -> bool:
    """Spin ``executor`` until ``condition()`` is true or ``timeout_s`` passed; returns it."""
    deadline = time.monotonic() + timeout_s
    while not condition() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)
    return bool(condition())


def wait_for(condition, timeout_s: float = 15.0, what: str = "a condition"):
    """Poll ``condition()`` (without spinning: for things other threads or processes do)
    until it returns a true value, and return that; AssertionError after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


def run_fresh_interpreter(script: str, *args, timeout_s: float = 600.0):
    """Run ``script`` in a fresh Python interpreter (``python -c script args...``, this
    environment) and return the JSON its last line of output prints; AssertionError with its
    stderr if it fails. For what only a new process shows, such as what numba compiles when."""
    done = subprocess.run([sys.executable, "-c", script, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout_s, env=dict(os.environ))
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])
