"""Beam patterns: piston and rectangular aperture, widths, directivity, beam angles."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from _acoustics_data import constant
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.special import j1

from fewbeam.acoustics import (
    equivalent_two_way_beam_angle_sr,
    equivalent_two_way_beam_width_rad,
    piston_beam_pattern,
    piston_beamwidth,
    piston_directivity_index_db,
    piston_ka_from_beamwidth,
    rectangular_beam_pattern,
    rectangular_beamwidth,
    rectangular_directivity_index_db,
    rectangular_length_from_beamwidth,
)
from fewbeam.errors import InputError


def slow_piston(ka: float, theta: float) -> float:
    """The pattern from its definition, one float at a time."""
    x = ka * math.sin(theta)
    return 1.0 if x == 0.0 else (2.0 * float(j1(x)) / x) ** 2


def quad_over_lobes(fn: object, ka: float) -> float:
    """∫_0^{π/2} fn(θ) dθ by adaptive quadrature, split at every null of the pattern."""
    nulls = [0.0]
    k = 1
    while True:
        # zeros of J1 are close to (k + 1/4) π for large k; use the exact first few.
        x = [3.8317059702, 7.0155866698, 10.1734681351][k - 1] if k <= 3 else (k + 0.25) * math.pi
        if x >= ka:
            break
        nulls.append(math.asin(x / ka))
        k += 1
    nulls.append(math.pi / 2)
    return sum(
        quad(fn, a, b, epsabs=1e-13, epsrel=1e-11, limit=200)[0]  # type: ignore[arg-type]
        for a, b in itertools.pairwise(nulls)
    )


def test_piston_on_axis_and_minus_3db_point() -> None:
    x3, tol = constant("piston_minus3db_x")
    assert piston_beam_pattern(10.0, 0.0) == 1.0
    # The one-way -3 dB point of the pattern, at the required 1e-3 in ka sin θ.
    width = piston_beamwidth(20.0, 3.0)
    assert abs(20.0 * math.sin(width / 2.0) - x3) < tol
    b = piston_beam_pattern(20.0, width / 2.0)
    assert 10.0 * math.log10(b) == pytest.approx(-3.0, abs=1e-9)


def test_piston_null_and_first_side_lobe_match_bessel_tables() -> None:
    x_null, tol = constant("piston_first_null_x")
    x_side, tol_side = constant("piston_first_sidelobe_x")
    level_side, tol_level = constant("piston_first_sidelobe_db")
    ka = 10.0
    assert piston_beam_pattern(ka, math.asin(x_null / ka)) < 1e-12
    xs = x_null + np.linspace(-1e-5, 1e-5, 201)
    assert abs(xs[np.argmin(piston_beam_pattern(ka, np.arcsin(xs / ka)))] - x_null) <= tol
    # The side-lobe peak is where the derivative of J1(x)/x, i.e. -J2(x)/x, changes sign.
    step = 1e-7
    near = piston_beam_pattern(ka, np.arcsin(np.array([x_side - step, x_side, x_side + step]) / ka))
    assert near[1] >= near[0]
    assert near[1] >= near[2]
    assert tol_side <= 1e-6
    b = near[1]
    assert abs(10.0 * math.log10(b) - level_side) < tol_level


def test_piston_matches_slow_oracle_and_broadcasts() -> None:
    rng = np.random.default_rng(3)
    ka = rng.uniform(0.5, 60.0, size=(4, 1))
    theta = rng.uniform(-math.pi / 2, math.pi / 2, size=(1, 7))
    out = piston_beam_pattern(ka, theta)
    assert out.shape == (4, 7)
    slow = [[slow_piston(float(k), float(t)) for t in theta[0]] for k in ka[:, 0]]
    np.testing.assert_allclose(out, slow, rtol=1e-12, atol=1e-15)
    assert isinstance(piston_beam_pattern(3.0, 0.2), float)


def test_piston_is_zero_behind_the_baffle() -> None:
    assert piston_beam_pattern(5.0, 2.0) == 0.0
    assert piston_beam_pattern(5.0, -math.pi) == 0.0


@settings(max_examples=80, deadline=None)
@given(ka=st.floats(0.01, 500.0), theta=st.floats(-4.0, 4.0))
def test_patterns_are_within_zero_and_one(ka: float, theta: float) -> None:
    b = piston_beam_pattern(ka, theta)
    assert 0.0 <= b <= 1.0
    u = math.sin(theta)
    r = rectangular_beam_pattern(ka, ka / 2.0, u, u / 2.0)
    assert 0.0 <= r <= 1.0


@settings(max_examples=60, deadline=None)
@given(
    width=st.floats(0.01, 3.0),
    level=st.floats(0.5, 15.0),
    two_way=st.booleans(),
)
def test_ka_beamwidth_round_trip(width: float, level: float, two_way: bool) -> None:
    ka = piston_ka_from_beamwidth(width, level, two_way=two_way)
    assert piston_beamwidth(ka, level, two_way=two_way) == pytest.approx(width, rel=1e-10)
    # The pattern's loss at the half width is the requested level.
    b = piston_beam_pattern(ka, width / 2.0)
    loss = -10.0 * math.log10(b) * (2.0 if two_way else 1.0)
    assert loss == pytest.approx(level, abs=1e-8)
    length = rectangular_length_from_beamwidth(width, level, two_way=two_way)
    assert rectangular_beamwidth(length, level, two_way=two_way) == pytest.approx(width, rel=1e-10)


def test_fewbeam_beams_five_db_two_way() -> None:
    widths = np.radians([10.0, 20.0])
    ka = piston_ka_from_beamwidth(widths, 5.0, two_way=True)
    assert ka.shape == (2,)
    # A two-way 5 dB contour is the one-way 2.5 dB contour.
    np.testing.assert_allclose(ka, piston_ka_from_beamwidth(widths, 2.5), rtol=1e-12)
    np.testing.assert_allclose(ka[0] / ka[1], math.sin(widths[1] / 2) / math.sin(widths[0] / 2))


def test_directivity_index_against_quadrature_and_limits() -> None:
    for ka in (0.5, 2.0, 7.0, 25.0):
        # DI = 10 log10(4π / ∫ b dΩ), the baffled piston radiating into the front half-space.
        integral = (
            2.0 * math.pi * quad_over_lobes(lambda t, k=ka: slow_piston(k, t) * math.sin(t), ka)
        )
        assert piston_directivity_index_db(ka) == pytest.approx(
            10.0 * math.log10(4.0 * math.pi / integral), abs=1e-6
        )
    assert piston_directivity_index_db(1000.0) == pytest.approx(60.0, abs=1e-3)
    assert piston_directivity_index_db(1e-6) == pytest.approx(10.0 * math.log10(2.0), abs=1e-9)
    # No cancellation trouble across the switch to the series.
    assert piston_directivity_index_db(0.0099) == pytest.approx(
        piston_directivity_index_db(0.0101), abs=1e-5
    )
    assert piston_directivity_index_db([[1.0], [2.0]]).shape == (2, 1)


def test_equivalent_beam_angle_against_quadrature_and_urick() -> None:
    for ka in (1.0, 5.0, 17.0, 40.0):
        psi = (
            2.0
            * math.pi
            * quad_over_lobes(lambda t, k=ka: slow_piston(k, t) ** 2 * math.sin(t), ka)
        )
        assert equivalent_two_way_beam_angle_sr(ka) == pytest.approx(psi, rel=1e-8)
        phi = 2.0 * quad_over_lobes(lambda t, k=ka: slow_piston(k, t) ** 2, ka)
        assert equivalent_two_way_beam_width_rad(ka) == pytest.approx(phi, rel=1e-8)
    urick_db, tol = constant("urick_psi_constant_db")
    ka = 200.0
    psi_db = 10.0 * math.log10(equivalent_two_way_beam_angle_sr(ka))
    assert psi_db - 20.0 * math.log10(1.0 / ka) == pytest.approx(urick_db, abs=tol)
    assert equivalent_two_way_beam_angle_sr(np.array([2.0, 4.0])).shape == (2,)
    # The ideal beam of solid angle ψ is wider than the two-way 3 dB cone, narrower than 5 dB.
    ka = 30.0
    for level, relation in ((3.0, -1), (5.0, 1)):
        w = piston_beamwidth(ka, level, two_way=True)
        cone = 2.0 * math.pi * (1.0 - math.cos(w / 2.0))
        assert (equivalent_two_way_beam_angle_sr(ka) - cone) * relation < 0


def test_rectangular_pattern_is_separable_sinc_squared() -> None:
    lx, ly = 12.0, 4.0
    u = np.linspace(-0.3, 0.3, 11)
    v = np.linspace(-0.3, 0.3, 11)[:, None]
    out = rectangular_beam_pattern(lx, ly, u, v)
    assert out.shape == (11, 11)
    slow = [
        [
            (math.sin(math.pi * lx * uu) / (math.pi * lx * uu) if uu else 1.0) ** 2
            * (math.sin(math.pi * ly * vv) / (math.pi * ly * vv) if vv else 1.0) ** 2
            for uu in u
        ]
        for vv in v[:, 0]
    ]
    np.testing.assert_allclose(out, slow, rtol=1e-12, atol=1e-15)
    # Half-power of sinc² at π L sin θ = 1.3916 (Urick 1983, Table 3.2).
    w = rectangular_beamwidth(lx, 10.0 * math.log10(2.0))
    assert math.pi * lx * math.sin(w / 2.0) == pytest.approx(1.39156, abs=1e-4)
    assert rectangular_beam_pattern(lx, ly, 1.0 / lx, 0.0) < 1e-30  # first null
    assert rectangular_directivity_index_db(lx, ly) == pytest.approx(
        10.0 * math.log10(4.0 * math.pi * lx * ly)
    )


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: piston_beam_pattern(0.0, 0.1), r"piston_beam_pattern: ka must be > 0"),
        (lambda: piston_beam_pattern(5.0, np.nan), r"off_axis_rad must be finite"),
        (lambda: piston_beamwidth(1.0, 3.0), r"ka must be >= 1.6137"),
        (lambda: piston_beamwidth(10.0, 0.0), r"piston_beamwidth: level_db must be > 0"),
        (lambda: piston_ka_from_beamwidth(0.0, 5.0, True), r"full_width_rad must be > 0 rad"),
        (lambda: piston_ka_from_beamwidth(3.5, 5.0, True), r"full_width_rad must be < 3.14159"),
        (lambda: piston_ka_from_beamwidth(0.2, -5.0), r"level_db must be > 0"),
        (lambda: piston_ka_from_beamwidth(0.2, [3.0, 5.0]), r"level_db must be a scalar in dB"),
        (lambda: piston_directivity_index_db(-1.0), r"piston_directivity_index_db: ka"),
        (lambda: equivalent_two_way_beam_angle_sr(0.0), r"equivalent_two_way_beam_angle_sr: ka"),
        (lambda: equivalent_two_way_beam_width_rad(-2.0), r"equivalent_two_way_beam_width_rad"),
        (lambda: rectangular_beam_pattern(0.0, 1.0, 0.0, 0.0), r"length_x_wavelengths must be > 0"),
        (lambda: rectangular_beam_pattern(1.0, -1.0, 0.0, 0.0), r"length_y_wavelengths"),
        (lambda: rectangular_beam_pattern(1.0, 1.0, 1.5, 0.0), r"direction_cosine_x must be <= 1"),
        (
            lambda: rectangular_beam_pattern(1.0, 1.0, 0.0, -2.0),
            r"direction_cosine_y must be >= -1",
        ),
        (lambda: rectangular_beamwidth(0.2, 3.0), r"length_wavelengths must be >= 0.44"),
        (lambda: rectangular_beamwidth(-1.0, 3.0), r"length_wavelengths must be > 0"),
        (lambda: rectangular_length_from_beamwidth(4.0, 3.0), r"full_width_rad must be < 3.14"),
        (lambda: rectangular_directivity_index_db(0.0, 1.0), r"rectangular_directivity_index_db"),
    ],
)
def test_errors(call: object, match: str) -> None:
    with pytest.raises(InputError, match=match):
        call()  # type: ignore[operator]


def test_piston_pattern_never_exceeds_one_near_the_axis() -> None:
    """Found by hypothesis: ka = 0.01 at 2e-6 rad gave 1 + 4e-16 (2 J1(x)/x rounded)."""
    x = np.geomspace(1e-12, 1e-2, 400)
    b = piston_beam_pattern(1.0, np.arcsin(x))
    assert np.all(b <= 1.0)
    assert np.all(np.diff(b) <= 0.0)  # falls off the axis
    assert float(piston_beam_pattern(0.01, 2.006e-06)) <= 1.0
    # The series meets the Bessel form at the switch.
    np.testing.assert_allclose(
        piston_beam_pattern(1.0, np.arcsin([0.999e-3, 1.001e-3])),
        [(2 * j1(v) / v) ** 2 for v in (0.999e-3, 1.001e-3)],
        rtol=1e-14,
    )
