"""Helpers for launch-free node tests: nodes built in-process and spun by an executor."""
import time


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
