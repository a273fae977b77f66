"""pytest fixtures for launch-free node tests, loaded by every pytest run of the workspace.

Registered as the ``pytest11`` entry point ``bogie_common`` (setup.py), so both the
repository's one run (``make test``) and each package's ``colcon test`` get them without a
conftest.py outside the package.

ROS isolation: a test that asks for ``ros_context`` gets its own rclpy Context, initialised
with a ROS_DOMAIN_ID that no other test of this run (nor, with high probability, of a
parallel run on the same machine) uses, so DDS discovery never mixes two tests' traffic.
The context is shut down after the test. ``ros_domain_id`` alone is for tests that start
nodes in subprocesses (pass it as ROS_DOMAIN_ID). The ``slow`` marker is registered here
too, so ``--strict-markers`` accepts it in every package. ``tiny_tmpfs`` makes a real
full disk (a small tmpfs; root only, else the test is skipped with the reason).
``split_histories`` is the hypothesis strategy of the rainflow counters' property tests: they
demand the same answer for a history however it is split, and draw the history and the split
the same way.
"""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import strategies as st

from .testing import next_domain_id


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: takes more than a few seconds")


@pytest.fixture
def ros_domain_id() -> int:
    """A fresh ROS_DOMAIN_ID, for tests that start nodes in subprocesses."""
    return next_domain_id()


@pytest.fixture
def ros_context(ros_domain_id):
    """An initialised rclpy Context on its own domain; shut down after the test."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context, domain_id=ros_domain_id)
    try:
        yield context
    finally:
        if context.ok():
            rclpy.shutdown(context=context)


@pytest.fixture
def tiny_tmpfs(tmp_path):
    """``tiny_tmpfs(size_bytes)`` -> a folder on a tmpfs of that size (a full disk on demand);
    skipped when this process cannot mount one (not root, or no mount permission)."""
    mounted = []

    def mount(size_bytes: int) -> Path:
        point = tmp_path / f"tmpfs{len(mounted)}"
        point.mkdir()
        if os.geteuid() != 0 or shutil.which("mount") is None:
            pytest.skip("mounting a tmpfs needs root (a full disk cannot be made otherwise)")
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size_bytes}", "tmpfs", str(point)],
                              capture_output=True, text=True)
        if done.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
        mounted.append(point)
        return point

    yield mount
    for point in mounted:
        subprocess.run(["umount", "-l", str(point)], capture_output=True)


def split_histories(make_history, kinds, max_samples, max_channels, max_cuts):
    """Strategy of ``(x, cuts)``: ``x = make_history(rng, n, n_channels, kind)`` for a random
    seed, ``n`` in 0..max_samples, ``n_channels`` in 1..max_channels and ``kind`` one of
    ``kinds``; ``cuts`` up to ``max_cuts`` sorted split points in 0..n for ``np.split``
    (empty and one-sample pieces included)."""
    @st.composite
    def draw_split(draw):
        rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
        n = draw(st.integers(0, max_samples))
        x = make_history(rng, n, draw(st.integers(1, max_channels)), draw(st.sampled_from(kinds)))
        return x, np.sort(rng.integers(0, n + 1, size=draw(st.integers(0, max_cuts))))
    return draw_split()
