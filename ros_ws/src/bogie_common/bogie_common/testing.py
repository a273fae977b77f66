"""Helpers for launch-free node tests: nodes built in-process and spun by an executor.

The fixtures built on them (``ros_context``, ``ros_domain_id``) are in
:mod:`bogie_common.pytest_plugin`.
"""
import collections
import fcntl
import itertools
import json
import os
import subprocess
import sys
import tempfile
import time

# Fast DDS accepts domain ids 0..232; keep clear of 0 (the default a user's live
# graph runs on). A per-process offset spreads concurrent processes over the ids, and each id
# handed out is claimed machine-wide (an flock on a file per id), so that test and benchmark
# processes running at the same time never share a domain: a shared domain means one graph's
# blocks reach another's nodes (gaps, rejected and extra blocks, flaky tests).
_DOMAIN_FIRST, _DOMAIN_LAST = 1, 232
_domain_counter = itertools.count(os.getpid() * 7)
_CLAIMS_DIR = os.path.join(tempfile.gettempdir(), "bogie_ros_domains")
# The claims this process holds: the last few ids it handed out (a test may use two at once).
_claims: collections.deque = collections.deque()
_CLAIMS_KEPT = 8

# The longest wait for a graph's first results: on a cold start (CI's clean clone, nothing
# compiled) the nodes compile their numba kernels first, a minute or more on a loaded
# 2-core machine. A wait ends as soon as its condition holds, so the bound costs nothing.
COLD_START_S = 300.0


def _claim(domain_id: int) -> bool:
    """Whether this process now holds ``domain_id`` (no other process holds it); the claim is
    released when this process has handed out _CLAIMS_KEPT newer ids, or ends."""
    os.makedirs(_CLAIMS_DIR, exist_ok=True)
    fd = os.open(os.path.join(_CLAIMS_DIR, f"{domain_id}.lock"), os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return False
    _claims.append(fd)
    while len(_claims) > _CLAIMS_KEPT:
        os.close(_claims.popleft())
    return True


def next_domain_id() -> int:
    """A domain id in [1, 232] not handed out before in this process (cycling after 232) and
    held by no other process of this machine (when every id is held, the next one anyway)."""
    span = _DOMAIN_LAST - _DOMAIN_FIRST + 1
    for _ in range(span):
        domain_id = _DOMAIN_FIRST + next(_domain_counter) % span
        try:
            if _claim(domain_id):
                return domain_id
        except OSError:             # no writable temporary folder: unclaimed
            return domain_id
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
