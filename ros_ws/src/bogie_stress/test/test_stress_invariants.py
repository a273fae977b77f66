"""Closed-form tensor invariants and the fused superposition kernel against numpy's LAPACK
eigensolver (numpy.linalg.eigvalsh) and textbook cases."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from bogie_stress.tensor_invariants import (max_principal, principal_stresses,
                                            signed_von_mises, superposed_measure, von_mises)


def as_matrix(t):
    sx, sy, sz, txy, tyz, tzx = t
    return np.array([[sx, txy, tzx], [txy, sy, tyz], [tzx, tyz, sz]])


finite = st.floats(-1e9, 1e9, allow_nan=False, allow_infinity=False)


@settings(max_examples=300, deadline=None)
@given(arrays(np.float64, (6,), elements=finite))
def test_principal_stresses_equal_lapack_eigenvalues(tensor):
    expected = np.linalg.eigvalsh(as_matrix(tensor))[::-1]
    scale = max(np.abs(tensor).max(), 1.0)
    np.testing.assert_allclose(principal_stresses(tensor), expected, rtol=0, atol=1e-9 * scale)


@settings(max_examples=200, deadline=None)
@given(st.floats(-1e8, 1e8), st.floats(-1e8, 1e8), st.floats(0, 1e-6), st.integers(0, 2**31))
def test_near_degenerate_principal_stresses(a, b, split, seed):
    """Double and triple roots (uniaxial, hydrostatic states) in a random orientation."""
    rotation, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    matrix = rotation @ np.diag([a, a + split * abs(a), b]) @ rotation.T
    tensor = np.array([matrix[0, 0], matrix[1, 1], matrix[2, 2],
                       matrix[0, 1], matrix[1, 2], matrix[0, 2]])
    expected = np.linalg.eigvalsh(matrix)[::-1]
    scale = max(abs(a), abs(b), 1.0)
    np.testing.assert_allclose(principal_stresses(tensor), expected, rtol=0, atol=1e-8 * scale)


def test_von_mises_equals_principal_form():
    """sigma_vm = sqrt(((s1-s2)^2 + (s2-s3)^2 + (s3-s1)^2) / 2) from LAPACK's principals."""
    tensors = np.random.default_rng(1).normal(scale=1e8, size=(500, 6))
    s = np.linalg.eigvalsh(np.array([as_matrix(t) for t in tensors]))
    expected = np.sqrt(((s[:, 0] - s[:, 1]) ** 2 + (s[:, 1] - s[:, 2]) ** 2
                        + (s[:, 2] - s[:, 0]) ** 2) / 2)
    np.testing.assert_allclose(von_mises(tensors), expected, rtol=1e-12)


@pytest.mark.parametrize("tensor, vm, s1, signed", [
    ((100.0, 0, 0, 0, 0, 0), 100.0, 100.0, 100.0),              # uniaxial tension
    ((-100.0, 0, 0, 0, 0, 0), 100.0, 0.0, -100.0),              # uniaxial compression
    ((0, 0, 0, 50.0, 0, 0), np.sqrt(3) * 50, 50.0, np.sqrt(3) * 50),   # pure shear: tie -> +
    ((-80.0, -80.0, -80.0, 0, 0, 0), 0.0, -80.0, 0.0),          # hydrostatic
    ((30.0, -120.0, 0, 0, 0, 0), np.sqrt(30**2 + 30 * 120 + 120**2), 30.0,
     -np.sqrt(30**2 + 30 * 120 + 120**2)),                      # compression dominates
    ((1.0, -1.0, -3.0, 0, 0, 0), np.sqrt(12.0), 1.0, -np.sqrt(12.0)),  # s3 = tr S: det(S - tr S I)
                                                                # = 0, yet no tie: |s3| > |s1|
])
def test_textbook_states(tensor, vm, s1, signed):
    assert von_mises(np.array(tensor)) == pytest.approx(vm, abs=1e-9)
    assert max_principal(np.array(tensor)) == pytest.approx(s1, abs=1e-9)
    assert signed_von_mises(np.array(tensor)) == pytest.approx(signed, abs=1e-9)


@pytest.mark.parametrize("scale", [1e-162, 2.0 ** -1000, 1e-300, 1e-120, 1.0, 1e250])
@pytest.mark.parametrize("unit, vm, s1, signed", [
    # Hypothesis found the first (at 1e-162 Pa): von Mises 0 (the squares underflow), sign undecided
    ((-3.0, -3.0, -3.0, 1.0, 0, 1.0), np.sqrt(6.0), -3.0 + np.sqrt(2.0), -np.sqrt(6.0)),
    # ... and this one's sign came out + (principal stresses 0, -2 +- sqrt 2)
    ((-1.0, -3.0, 0, -1.0, 0, 0), np.sqrt(10.0), 0.0, -np.sqrt(10.0)),
    ((0, 0, 0, 1.0, 0, 0), np.sqrt(3.0), 1.0, np.sqrt(3.0)),    # pure shear: tie -> +
    ((2.0, 2.0, 2.0, 0, 0, 0), 0.0, 2.0, 0.0),                  # hydrostatic
])
def test_measures_of_tiny_and_huge_tensors_are_the_unit_tensors_scaled(unit, vm, s1, signed, scale):
    """Every measure is positively homogeneous of degree one: far below or above any stress
    in Pa (where the fast forms' squares and cubes underflow or overflow) it still is."""
    tensor = np.array(unit) * scale
    assert von_mises(tensor) == pytest.approx(vm * scale, rel=1e-12, abs=0)
    assert max_principal(tensor) == pytest.approx(s1 * scale, rel=1e-12, abs=1e-15 * scale)
    assert signed_von_mises(tensor) == pytest.approx(signed * scale, rel=1e-12, abs=0)
    assert principal_stresses(tensor)[0] == pytest.approx(s1 * scale, rel=1e-12, abs=1e-15 * scale)
    forces = np.array([[scale]])            # the fused kernel, the tensor as one unit-load case
    assert superposed_measure(np.array(unit)[None, None], forces, "signed_von_mises")[0, 0] == pytest.approx(
        signed * scale, rel=1e-12, abs=0)


def test_vectorised_over_leading_axes():
    tensors = np.random.default_rng(2).normal(size=(4, 5, 6))
    flat = principal_stresses(tensors.reshape(-1, 6)).reshape(4, 5, 3)
    assert principal_stresses(tensors).shape == (4, 5, 3)
    np.testing.assert_array_equal(principal_stresses(tensors), flat)


def tensor_of(matrix):
    return np.array([matrix[0, 0], matrix[1, 1], matrix[2, 2],
                     matrix[0, 1], matrix[1, 2], matrix[0, 2]])


def rotated(principal, seed):
    rotation, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return tensor_of(rotation @ np.diag(principal) @ rotation.T)


magnitude = st.floats(1e-3, 1e9)
#: Principal stresses (a, b, c) of states where the sign is delicate: near ties |s1| ~ |s3|
#: at relative distances down to 1e-9, pure shear, hydrostatic, uniaxial +/-, and the
#: states where det(S - tr S I) = 0 without a tie (s1 = tr S or s3 = tr S).
special_states = st.one_of(
    st.builds(lambda a, b, d: (a, b * a, -a * (1 + d)), magnitude, st.floats(-1, 1),
              st.floats(-1e-3, 1e-3).filter(lambda d: abs(d) >= 1e-9)),
    st.builds(lambda a: (a, 0.0, -a), magnitude),
    st.builds(lambda a: (a, a, a), st.floats(-1e9, 1e9)),
    st.builds(lambda a: (a, 0.0, 0.0), st.floats(-1e9, 1e9)),
    st.builds(lambda a, b: (a, b * a, -(1 + b) * a), st.floats(-1e9, 1e9), st.floats(-1, 1)),
)


def assert_signed_von_mises_like_lapack(tensors):
    """|signed| is von Mises of LAPACK's principal stresses; its sign is that of the one of
    largest magnitude wherever |s1| and |s3| differ by more than round-off (1e-11 of the
    largest, against LAPACK's ~1e-15); ties may take either sign."""
    s = np.linalg.eigvalsh(np.array([as_matrix(t) for t in tensors]))
    size = np.abs(s).max(axis=1)
    u = s / np.where(size > 0, size, 1.0)[:, None]     # at unit size: tiny tensors' squares do not underflow
    vm = size * np.sqrt(((u[:, 0] - u[:, 1]) ** 2 + (u[:, 1] - u[:, 2]) ** 2 + (u[:, 2] - u[:, 0]) ** 2) / 2)
    signed = signed_von_mises(tensors)
    np.testing.assert_allclose(np.abs(signed), vm, rtol=0, atol=1e-9 * max(size.max(), 1.0))
    clear = np.abs(np.abs(s[:, 2]) - np.abs(s[:, 0])) > 1e-11 * size
    expected = np.where(np.abs(s[:, 2]) > np.abs(s[:, 0]), 1.0, -1.0)
    np.testing.assert_array_equal(np.sign(signed[clear & (vm > 0)]), expected[clear & (vm > 0)])


@settings(max_examples=300, deadline=None)
@given(arrays(np.float64, (20, 6), elements=finite))
def test_signed_von_mises_sign_equals_lapack_on_random_tensors(tensors):
    assert_signed_von_mises_like_lapack(tensors)


@settings(max_examples=400, deadline=None)
@given(special_states, st.integers(0, 2**31), st.booleans())
def test_signed_von_mises_sign_equals_lapack_on_delicate_states(principal, seed, axes):
    """In a random orientation and in the principal axes (where the minors the sign is
    computed from vanish exactly for pure shear, uniaxial and the det = 0 states)."""
    tensor = tensor_of(np.diag(principal)) if axes else rotated(principal, seed)
    assert_signed_von_mises_like_lapack(tensor[None])


@settings(max_examples=300, deadline=None)
@given(arrays(np.float64, (20, 3), elements=finite), st.integers(0, 2**31))
def test_plane_stress_signed_von_mises_like_lapack(components, seed):
    """Plane stress (szz = tyz = tzx = 0, as at every shell point) takes the closed form of
    the sign (that of sx + sy); against LAPACK as for 3-D tensors, with exact ties
    (sx = -sy: principal stresses r, 0, -r, which take +) and near ties mixed in; tiny and
    huge tensors (the scaled route) too."""
    tensors = np.zeros((20, 6))
    tensors[:, [0, 1, 3]] = components
    rng = np.random.default_rng(seed)
    tie = rng.random(20) < 0.3
    tensors[tie, 1] = -tensors[tie, 0]
    near = ~tie & (rng.random(20) < 0.3)
    nudge = rng.choice([-1.0, 1.0], near.sum()) * 2.0 ** -rng.integers(20, 52, near.sum())
    tensors[near, 1] = -tensors[near, 0] * (1.0 + nudge)
    assert_signed_von_mises_like_lapack(tensors)
    signed = signed_von_mises(tensors)
    assert np.all(signed[tie] >= 0.0)
    exact = (tensors[:, 0] + tensors[:, 1]) >= 0.0     # the computed sum has the exact sum's sign
    nonzero = von_mises(tensors) > 0
    np.testing.assert_array_equal((signed >= 0.0)[nonzero], exact[nonzero])


@settings(max_examples=100, deadline=None)
@given(st.integers(1, 6), st.integers(1, 30), st.integers(1, 20), st.integers(0, 2**31))
def test_fused_superposition_equals_matrix_product_then_lapack(n_channels, n_points,
                                                               n_samples, seed):
    """The fused kernel against numpy's matrix product of the same unit tensors and forces,
    reduced by LAPACK's eigenvalues; one point is a pure shear per channel (a tie)."""
    rng = np.random.default_rng(seed)
    unit = rng.normal(scale=1e3, size=(n_channels, n_points, 6))
    unit[:, 0] = [0.0, 0.0, 0.0, 1e3, 0.0, 0.0]
    forces = rng.normal(scale=3e4, size=(n_samples, n_channels))
    tensors = (forces @ unit.reshape(n_channels, -1)).reshape(n_samples, n_points, 6)
    s = np.linalg.eigvalsh(np.array([as_matrix(t) for t in tensors.reshape(-1, 6)]))
    s = s.reshape(n_samples, n_points, 3)
    vm = np.sqrt(((s[..., 0] - s[..., 1]) ** 2 + (s[..., 1] - s[..., 2]) ** 2
                  + (s[..., 2] - s[..., 0]) ** 2) / 2)
    atol = 1e-12 * np.abs(s).max()
    np.testing.assert_allclose(superposed_measure(unit, forces, "von_mises"), vm,
                               rtol=1e-10, atol=atol)
    np.testing.assert_allclose(superposed_measure(unit, forces, "max_principal"), s[..., 2],
                               rtol=0, atol=1e-9 * np.abs(s).max())
    signed = superposed_measure(unit, forces, "signed_von_mises")
    np.testing.assert_allclose(np.abs(signed), vm, rtol=1e-10, atol=atol)
    clear = np.abs(np.abs(s[..., 2]) - np.abs(s[..., 0])) > 1e-11 * np.abs(s).max(axis=-1)
    expected = np.where(np.abs(s[..., 2]) > np.abs(s[..., 0]), 1.0, -1.0)
    np.testing.assert_array_equal(np.sign(signed[clear]), expected[clear])
    assert np.all(signed[:, 0] > 0)                   # pure shear: the tie takes +


def test_superposition_rounds_once_per_channel():
    """Each channel's term is added by a fused multiply-add (one rounding): with a = 1 + 2^-27,
    a * a - (1 + 2^-26) is exactly 2^-54 (Python's exact fractions agree), which the sum gives,
    where rounding the product first would leave 0."""
    from fractions import Fraction
    a = 1.0 + 2.0 ** -27
    unit = np.zeros((2, 1, 6))
    unit[:, 0, 0] = [1.0, a]                       # uniaxial: von Mises = |sxx| exactly
    forces = np.array([[-(1.0 + 2.0 ** -26), a]])
    exact = Fraction(forces[0, 0]) * Fraction(unit[0, 0, 0]) + Fraction(forces[0, 1]) * Fraction(unit[1, 0, 0])
    assert exact == Fraction(2) ** -54 and forces[0, 0] * unit[0, 0, 0] + forces[0, 1] * unit[1, 0, 0] == 0.0
    assert superposed_measure(unit, forces, "von_mises")[0, 0] == 2.0 ** -54
