"""The residue damage kept between calls (``residue_damage.ResidueDamage``, behind
``StreamingRainflow.damage_with_residue``) is the residue's half cycles summed anew, to the bit,
whatever the blocks, and the half-cycle Miner damage of the residue points (an independent sum)."""
import math

import numpy as np
from scipy.signal import lfilter

from bogie_fatigue import damage, mean_stress, sn
from bogie_fatigue.rainflow import StreamingRainflow
from bogie_fatigue.residue_damage import ResidueDamage


def _model():
    return damage.FatigueModel(sn.shigley_estimate(490e6), mean_stress.MeanStressCorrection("goodman", sut=490e6))


def _noise(rng, n, n_channels, std_pa):
    """Stationary filtered noise (AR(1), coefficient 0.95) of standard deviation ``std_pa``."""
    return lfilter([1.0], [1.0, -0.95], rng.normal(size=(n, n_channels)), axis=0) * std_pa * math.sqrt(1 - 0.95 ** 2)


def _from_scratch(stream):
    return stream.damage + ResidueDamage()(stream._pool_v, stream._offset, stream._plen, stream._top_v, stream._m)


def test_kept_residue_damage_is_the_sum_anew_after_every_block():
    rng = np.random.default_rng(17)
    model = _model()
    n_channels, n = 37, 6000
    # Filtered noise (residues of tens of points), a ramp that grows one channel's residue past
    # its pool (the layout changes), and a constant channel (an empty residue).
    x = _noise(rng, n, n_channels, 50e6)
    x[:, 3] = 150e6 * np.sin(np.arange(n) * 0.05) * np.linspace(1.0, 0.0, n)
    x[:, 5] = 20e6
    stream = StreamingRainflow(n_channels, model=model, initial_capacity=4, threads=1)
    cuts = np.sort(rng.choice(np.arange(1, n), size=80, replace=False))
    for block in np.split(x, cuts):
        stream.push(block)
        kept = stream.damage_with_residue
        np.testing.assert_array_equal(kept, _from_scratch(stream))
    assert stream.residue_lengths().max() > 4   # the pool grew
    for c in range(n_channels):
        points = stream.residue(c)
        a, b = points[:-1], points[1:]
        half = model.cycle_damage(np.abs(a - b), 0.5 * (a + b), 0.5)
        assert math.isclose(kept[c] - stream.damage[c], math.fsum(half), rel_tol=1e-12, abs_tol=1e-300)


def test_a_restored_stream_gives_the_same_residue_damage():
    rng = np.random.default_rng(3)
    model = _model()
    x = _noise(rng, 3000, 9, 50e6)
    stream = StreamingRainflow(9, model=model, threads=1)
    stream.push(x[:1000])
    stream.damage_with_residue
    restored = StreamingRainflow.from_state(stream.get_state(), model=model, threads=1)
    for part in (x[1000:1001], x[1001:2500], x[2500:]):
        stream.push(part)
        restored.push(part)
        np.testing.assert_array_equal(restored.damage_with_residue, stream.damage_with_residue)
