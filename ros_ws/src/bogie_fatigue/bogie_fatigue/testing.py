"""Hypothesis strategies shared by the property tests of the rainflow counters.

Not used by the library itself (it imports hypothesis, a test requirement): the counters'
tests demand the same answer for a history however it is split, and draw the history and
the split the same way.
"""
import numpy as np
from hypothesis import strategies as st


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
