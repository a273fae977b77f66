"""Miner damage, life and remaining life; constant amplitude damage = n / N."""
import math

import numpy as np
import pytest

from bogie_fatigue import _kernel, damage, mean_stress, sn
from bogie_fatigue.rainflow import StreamingRainflow, count_cycles


def test_constant_amplitude_damage_is_n_over_n():
    # sigma_a = 300 MPa fully reversed, n = 5000 cycles, Shigley estimate Sut = 490 MPa at R = 50 %:
    # N = (S / a)^(1 / b), a = (f Sut)^2 / Se, b = -log(f Sut / Se) / 3 with Se = 245 MPa.
    f = sn.fatigue_strength_fraction(490e6)
    a = (f * 490e6) ** 2 / 245e6
    b = -math.log10(f * 490e6 / 245e6) / 3
    n_life = (300e6 / a) ** (1 / b)
    n = 5000
    x = 300e6 * (-1.0) ** np.arange(2 * n + 1)
    model = damage.FatigueModel(sn.shigley_estimate(490e6))
    d = model.damage(count_cycles(x))
    assert d == pytest.approx(n / n_life, rel=1e-13)
    s = StreamingRainflow(1, model=model)
    s.push(x[:, None])
    assert s.damage_with_residue[0] == pytest.approx(n / n_life, rel=1e-13)
    assert damage.life(d) == pytest.approx(n_life / n, rel=1e-13)


def test_goodman_corrected_constant_amplitude():
    # amplitude 150 MPa at mean 100 MPa, Goodman with Sut = 490 MPa: 150 / (1 - 100/490)
    curve = sn.shigley_estimate(490e6)
    model = damage.FatigueModel(curve, mean_stress.MeanStressCorrection("goodman", sut=490e6))
    sar = 150e6 / (1 - 100 / 490)
    x = 100e6 + 150e6 * (-1.0) ** np.arange(201)
    assert model.damage(count_cycles(x)) == pytest.approx(100 / curve.cycles_to_failure(sar), rel=1e-13)


def test_mean_at_ultimate_gives_infinite_damage_not_nan():
    model = damage.FatigueModel(sn.shigley_estimate(490e6), mean_stress.MeanStressCorrection("goodman", sut=490e6))
    assert model.cycle_damage(10e6, 495e6)[()] == math.inf


def test_miner_life_remaining():
    assert damage.miner_damage([10, 5, 7], [100, 50, math.inf]) == pytest.approx(0.2)
    assert damage.life(0.25) == 4.0
    assert damage.life(0.0) == math.inf
    assert damage.life(0.25, critical_damage=0.5) == 2.0
    rate = damage.damage_rate(0.2, 1000.0)                 # per km
    assert damage.remaining(0.2, rate) == pytest.approx(4000.0)
    assert damage.remaining(1.2, rate) == 0.0
    assert damage.remaining(0.2, 0.0) == math.inf
    with pytest.raises(ValueError, match="critical_damage"):
        damage.life(0.1, critical_damage=0.0)


def test_remaining_of_arrays_elementwise_and_broadcast():
    """(D_crit - D) / rate element by element, worked by hand: left 0.75 at 0.25 per km is 3 km;
    at or beyond D_crit nothing is left whatever the rate; a zero rate leaves forever."""
    d = np.array([0.25, 1.0, 2.0, 0.0, 0.5, np.inf])
    rate = np.array([0.25, 0.0, 3.0, 0.0, 1e-310, 1.0])
    left = damage.remaining(d, rate)
    assert left.tolist() == [3.0, 0.0, 0.0, math.inf, math.inf, 0.0]   # 0.5 / 1e-310 overflows to inf
    assert damage.remaining(d[:4], rate[:4], critical_damage=0.5).tolist() == [1.0, 0.0, 0.0, math.inf]
    grid = damage.remaining(np.array([[0.0], [0.5]]), np.array([0.5, 1.0]))   # broadcast (2, 1) x (2,)
    assert grid.shape == (2, 2) and grid.tolist() == [[2.0, 1.0], [1.0, 0.5]]
    for bad_d, bad_rate in ((np.nan, 1.0), (0.1, np.nan), ([0.1, 0.2], [1.0, -1e-300])):
        with pytest.raises(ValueError, match="rates must be >= 0"):
            damage.remaining(bad_d, bad_rate)

def test_damage_table_equals_per_hotspot_batch():
    rng = np.random.default_rng(3)
    x = 80e6 + 150e6 * np.cumsum(rng.standard_normal((5000, 4)), axis=0) / 70
    model = damage.FatigueModel(sn.fat_curve(80e6), mean_stress.MeanStressCorrection("none"))
    table = damage.damage_table(x, model, chunk_rows=333)
    for c in range(4):
        ref = model.damage(count_cycles(x[:, c]))
        assert table.damage_with_residue[c] == pytest.approx(ref, rel=1e-12)
        assert table.max_range_pa[c] == count_cycles(x[:, c])[:, 0].max()
    assert np.all(table.damage_closed <= table.damage_with_residue)
    np.testing.assert_allclose(table.life_repetitions(), 1 / table.damage_with_residue, rtol=1e-15)


def test_parameter_hash_changes_with_parameters():
    a = damage.FatigueModel(sn.shigley_estimate(490e6), mean_stress.MeanStressCorrection("goodman", sut=490e6))
    b = damage.FatigueModel(sn.shigley_estimate(490e6), mean_stress.MeanStressCorrection("goodman", sut=490e6))
    c = damage.FatigueModel(sn.shigley_estimate(490e6, reliability=0.99),
                            mean_stress.MeanStressCorrection("goodman", sut=490e6))
    assert a.parameter_hash() == b.parameter_hash() != c.parameter_hash()


def test_static_failure_in_stream_gives_inf_not_nan():
    # mean 500 MPa > Sut = 490 MPa: Goodman says static failure; the damage sum must be inf.
    model = damage.FatigueModel(sn.shigley_estimate(490e6), mean_stress.MeanStressCorrection("goodman", sut=490e6))
    x = np.array([0.0, 300e6, 100e6, 300e6, 450e6, 550e6, 450e6, 550e6, 0.0])
    s = StreamingRainflow(1, model=model)
    s.push(x[:, None])
    assert s.damage[0] == math.inf and s.damage_with_residue[0] == math.inf
    assert model.damage(count_cycles(x)) == math.inf


@pytest.mark.parametrize("curve", [sn.shigley_estimate(490e6, reliability=0.99),     # infinite life below Se
                                   sn.fat_curve(80e6),                                 # cut-off at 1e8 cycles
                                   sn.shigley_estimate(490e6, continuation="haibach")])
def test_buffered_damage_is_the_compensated_sum_of_each_cycles_damage(curve):
    # add_damage (the streaming counter's, which leaves cycles of infinite life out of its passes on
    # a curve without a tail) against cycle_damage one cycle at a time, summed in buffer order with
    # the same compensated step: the same bits, with cycles exactly at the endurance limit or cut-off,
    # just below it, of zero range and of static failure among them
    model = damage.FatigueModel(curve, mean_stress.MeanStressCorrection("goodman", sut=490e6))
    rng = np.random.default_rng(4)
    n, channels = 5000, 7
    last = float(curve.s_knots_pa[-1])
    r = 2.0 * np.concatenate([rng.uniform(0.3, 1.6, n - 6) * last, [last, np.nextafter(last, 0.0), 0.0, 2 * last,
                                                                      last, 1e3]])
    mean = np.concatenate([rng.uniform(-100e6, 150e6, n - 6), [0.0, 0.0, 0.0, 495e6, 0.0, 0.0]])
    count = rng.choice([0.5, 1.0], n)
    ch = rng.integers(0, channels, n)
    dsum, dcomp = np.zeros(channels), np.zeros(channels)
    _kernel.add_damage(ch, r, mean, count, n, model.kernel_model(), dsum, dcomp)
    each = model.cycle_damage(r, mean, count)
    ref_sum, ref_comp = np.zeros(channels), np.zeros(channels)
    for c, d in zip(ch, each):
        ref_sum[c], ref_comp[c] = _kernel._neumaier(ref_sum[c], ref_comp[c], d)
    assert np.array_equal(dsum, ref_sum) and np.array_equal(dcomp, ref_comp)
    assert (each == 0.0).any() and (each > 0.0).any() and np.isinf(each).any()
