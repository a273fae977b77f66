"""Checks of an incoming force block against a unit-stress table (ROS-free).

A block (bogie_msgs/ForceBlock) carries its channel names, n_samples, the sample period
[s] and row-major forces ``data_n`` [N]; units are fixed by those field names. A block is
usable only if its channels are exactly the table's (any order; columns are reordered
to the table's), its data has n_samples x n_channels finite values and its sample
period is finite and positive, and every force is within the plausibility bound
``max_abs_force_n`` (a sensor fault or a forged block scaled by 1e7 would otherwise
make the damage infinite for good). Anything else is a :class:`ForceBlockError` naming
the problem, for the node to report in /diagnostics.
"""
from __future__ import annotations

import numpy as np


#: Default plausibility bound of a suspension force [N]: 10 MN, about 100 times the static
#: wheel load of a 20 t axle, far above any force a bogie frame survives.
MAX_ABS_FORCE_N = 1.0e7


class ForceBlockError(ValueError):
    """A force block the stress node cannot use (the node rejects it and keeps running)."""


def block_forces(channel_names, n_samples: int, data_n, sample_period_s: float,
                 table_channels, max_abs_force_n: float = MAX_ABS_FORCE_N) -> np.ndarray:
    """Forces (n_samples, n_channels) [N] in ``table_channels`` order, or ForceBlockError.

    The usual block (the table's channels in its order, every force finite and plausible)
    costs one comparison of the names and one reduction; anything else goes through
    every check in turn, for the message that names the problem."""
    names = list(channel_names)
    expected = list(table_channels)
    in_order = names == expected
    if not in_order:
        missing = [name for name in expected if name not in names]
        extra = [name for name in names if name not in expected]
        if missing or extra:
            raise ForceBlockError(f"channel names do not match the stress table: missing "
                                  f"{missing}, extra {extra}")
        if len(set(names)) != len(names):
            raise ForceBlockError(f"duplicate channel names in {names}")
    if not (np.isfinite(sample_period_s) and sample_period_s > 0):
        raise ForceBlockError(f"sample_period_s must be a positive time in s "
                              f"(got {sample_period_s!r})")
    data = np.asarray(data_n, dtype=float)
    if int(n_samples) < 1 or data.size != int(n_samples) * len(names):
        raise ForceBlockError(f"block shape: {data.size} values for n_samples={n_samples} x "
                              f"{len(names)} channels")
    forces = data.reshape(int(n_samples), len(names))
    peak = float(np.abs(forces).max())
    if not (np.isfinite(peak) and peak <= max_abs_force_n):     # a NaN, an infinity or too large
        if not np.all(np.isfinite(forces)):
            bad = np.argwhere(~np.isfinite(forces))[0]
            raise ForceBlockError(f"NaN or Inf force (first at sample {bad[0]}, channel "
                                  f"{names[bad[1]]!r})")
        bad = np.unravel_index(int(np.abs(forces).argmax()), forces.shape)
        raise ForceBlockError(f"implausible force {forces[bad]:.4g} N (|F| > {max_abs_force_n:g} N) at "
                              f"sample {bad[0]}, channel {names[bad[1]]!r}")
    return forces if in_order else forces[:, [names.index(name) for name in expected]]
