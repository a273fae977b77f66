"""bogie_common.forwarding: a forwarded attribute reads the wrapped object's value, now, and is read-only."""
from __future__ import annotations

from types import SimpleNamespace

import pytest

from bogie_common.forwarding import forwarded


class Shell:
    """A node-like shell over a stage and a server."""

    gaps = forwarded("stage.tracker.gaps")
    url = forwarded("server.url", "The server's URL.")

    def __init__(self):
        self.stage = SimpleNamespace(tracker=SimpleNamespace(gaps=0))
        self.server = SimpleNamespace(url="http://127.0.0.1:8765/")


def test_a_forwarded_attribute_follows_the_wrapped_value():
    shell = Shell()
    assert (shell.gaps, shell.url) == (0, "http://127.0.0.1:8765/")
    shell.stage.tracker.gaps = 3
    assert shell.gaps == 3


def test_a_forwarded_attribute_is_read_only_and_documented():
    shell = Shell()
    with pytest.raises(AttributeError):
        shell.gaps = 5
    assert Shell.url.__doc__ == "The server's URL."
    assert Shell.gaps.__doc__ == "``self.stage.tracker.gaps`` (read-only)."
