"""The kernel's vectorisable exp and log against the C library (Python's math), in ulps."""
import math

import numpy as np
import pytest

from bogie_fatigue import _exp_log


def ulps(ours, reference):
    """|ours - reference| in units of the reference's last place."""
    return np.abs(ours - reference) / np.spacing(np.abs(reference))


def test_exp_within_one_ulp_of_the_c_library():
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.uniform(-745.0, 709.78, 100_000), rng.uniform(-1.0, 1.0, 50_000),
                        rng.uniform(-120.0, 0.0, 50_000), rng.uniform(-745.1, -708.0, 20_000),
                        [0.0, 1.0, -1.0, 0.5 * math.log(2.0), 709.78, -708.4, -744.4]])
    out = np.empty_like(x)
    _exp_log.exp_vec(x, out)
    reference = np.array([math.exp(v) for v in x])
    assert ulps(out, reference).max() <= 1.0
    assert out[np.flatnonzero(x == 0.0)[0]] == 1.0


def test_log_within_one_ulp_of_the_c_library():
    rng = np.random.default_rng(2)
    x = np.concatenate([10.0 ** rng.uniform(-307.0, 308.0, 100_000), rng.uniform(0.5, 2.0, 50_000),
                        rng.uniform(1e5, 1e9, 50_000), [1.0, 2.0, 0.5, math.sqrt(2.0), math.e, 1e-310, 5e-324]])
    out = np.empty_like(x)
    _exp_log.log_vec(x, out)
    reference = np.array([math.log(v) for v in x])
    assert ulps(out, reference).max() <= 1.0
    assert out[np.flatnonzero(x == 1.0)[0]] == 0.0


@pytest.mark.parametrize("x, expected", [(math.inf, math.inf), (-math.inf, 0.0), (709.8, math.inf),
                                         (-745.2, 0.0), (-1000.0, 0.0)])
def test_exp_limits(x, expected):
    out = np.empty(1)
    _exp_log.exp_vec(np.array([x]), out)
    assert out[0] == expected


@pytest.mark.parametrize("x, expected", [(math.inf, math.inf), (0.0, -math.inf)])
def test_log_limits(x, expected):
    out = np.empty(1)
    _exp_log.log_vec(np.array([x]), out)
    assert out[0] == expected
    _exp_log.log_vec(np.array([-1.0]), out)
    assert math.isnan(out[0])


def test_scaled_exp_vec_is_count_times_exp_bit_for_bit():
    # add_damage's three-loop exp: the same bits as count * exp(x) one by one, over the whole
    # range (subnormal and overflowing results, the clamps), and only the first n items written
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-760.0, 720.0, 100_000), rng.uniform(-1.0, 1.0, 10_000),
                        [0.0, -math.inf, math.inf, -745.2, 709.8, -708.4, 0.5 * math.log(2.0)]])
    scale = rng.choice([0.5, 1.0, 0.75], x.size)
    one_by_one = np.empty_like(x)
    _exp_log.exp_vec(x, one_by_one)
    n = x.size - 1
    out = np.full(x.size, -1.0)
    _exp_log.scaled_exp_vec(x, scale, n, out, np.empty(n, dtype=np.int64), np.empty(n), np.empty(n))
    assert np.array_equal(out[:n], scale[:n] * one_by_one[:n])
    assert out[n] == -1.0
