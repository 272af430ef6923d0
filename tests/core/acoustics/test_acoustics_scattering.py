"""Scattering strengths (Lambert, Chapman-Harris, volume) and target strengths."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam.acoustics import (
    VOLUME_BACKSCATTER_CLEAR_LAKE_DB,
    chapman_harris_surface_backscatter_db,
    cylinder_broadside_target_strength_db,
    cylinder_target_strength_db,
    lambert_backscatter_db,
    sphere_target_strength_db,
    volume_backscatter_db,
)
from fewbeam.errors import InputError


def test_lambert_normal_incidence_and_shape() -> None:
    assert lambert_backscatter_db(math.pi / 2) == pytest.approx(-27.0, abs=1e-12)
    assert lambert_backscatter_db(math.pi / 2, mu_db=-20.0) == pytest.approx(-20.0, abs=1e-12)
    g = np.radians([10.0, 30.0, 60.0])
    np.testing.assert_allclose(lambert_backscatter_db(g), -27.0 + 20.0 * np.log10(np.sin(g)))
    assert lambert_backscatter_db(0.0) == -np.inf
    assert lambert_backscatter_db(g, np.array([[-27.0], [-30.0]])).shape == (2, 3)


def chapman_harris_by_hand(theta_deg: float, wind_kn: float, f_hz: float) -> float:
    """Urick (1983) eq. 8.14 as printed: θ in degrees, v in knots, f in Hz."""
    beta = 158.0 * (wind_kn * f_hz ** (1.0 / 3.0)) ** -0.58
    return 3.3 * beta * math.log10(theta_deg / 30.0) - 42.4 * math.log10(beta) + 2.6


KNOTS = 1852.0 / 3600.0  # m/s per knot


def test_chapman_harris_against_the_printed_formula() -> None:
    for theta, w_kn, f_khz in ((5.0, 10.0, 1.0), (30.0, 20.0, 6.4), (15.0, 5.0, 200.0)):
        got = chapman_harris_surface_backscatter_db(math.radians(theta), w_kn * KNOTS, f_khz * 1e3)
        assert got == pytest.approx(chapman_harris_by_hand(theta, w_kn, f_khz * 1e3), abs=1e-9)
    out = chapman_harris_surface_backscatter_db(np.radians([[5.0], [20.0]]), [2.0, 8.0, 15.0], 2e5)
    assert out.shape == (2, 3)


def test_chapman_harris_takes_hertz_and_knots() -> None:
    """At 30° the log term vanishes: S = 2.6 − 42.4 log10 β. At 3.2 kHz and 10 kn,
    β = 158 (10 · 3200^(1/3))^−0.58 = 8.71 and S = −37.3 dB; the kHz form of the same fit
    has the constant 158 · 10^−0.58 = 41.6. The constant 107 with kHz (an earlier version)
    gives −54.7 dB, 17.4 dB too weak."""
    s = float(chapman_harris_surface_backscatter_db(math.radians(30.0), 10.0 * KNOTS, 3.2e3))
    assert s == pytest.approx(-37.30, abs=0.01)
    beta_khz = 158.0 * 10.0**-0.58 * (10.0 * 3.2 ** (1.0 / 3.0)) ** -0.58
    assert s == pytest.approx(2.6 - 42.4 * math.log10(beta_khz), abs=1e-9)
    old = 2.6 - 42.4 * math.log10(107.0 * (10.0 * 3.2 ** (1.0 / 3.0)) ** -0.58)
    assert s - old == pytest.approx(17.4, abs=0.05)
    # Stronger with wind and frequency at a given grazing angle (β falls).
    calm = chapman_harris_surface_backscatter_db(math.radians(10.0), 2.0, 3.2e3)
    windy = chapman_harris_surface_backscatter_db(math.radians(10.0), 10.0, 3.2e3)
    assert windy > calm


@settings(max_examples=50, deadline=None)
@given(
    g1=st.floats(0.01, math.pi / 2),
    g2=st.floats(0.01, math.pi / 2),
    w=st.floats(0.5, 20.0),
    f=st.floats(1e3, 5e5),
)
def test_chapman_harris_increases_with_grazing_angle(
    g1: float, g2: float, w: float, f: float
) -> None:
    lo, hi = sorted((g1, g2))
    assert chapman_harris_surface_backscatter_db(hi, w, f) >= chapman_harris_surface_backscatter_db(
        lo, w, f
    )


def test_volume_scattering_is_a_layer_value() -> None:
    assert VOLUME_BACKSCATTER_CLEAR_LAKE_DB == -70.0
    assert volume_backscatter_db(5.0) == -70.0
    np.testing.assert_array_equal(volume_backscatter_db([0.0, 3.0], [-60.0, -75.0]), [-60.0, -75.0])
    assert volume_backscatter_db(np.zeros((2, 4))).shape == (2, 4)


def test_target_strengths() -> None:
    assert sphere_target_strength_db(2.0) == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(
        sphere_target_strength_db([0.05, 0.5]), 10 * np.log10(np.array([0.05, 0.5]) ** 2 / 4)
    )
    a, length, lam = 0.04, 1.2, 1500.0 / 200e3
    broadside = cylinder_broadside_target_strength_db(a, length, lam)
    assert broadside == pytest.approx(10 * math.log10(a * length**2 / (2 * lam)))
    assert cylinder_target_strength_db(a, length, lam) == pytest.approx(broadside)
    # First null of the sinc, where k L sin θ = π.
    theta_null = math.asin(lam / (2 * length))
    assert cylinder_target_strength_db(a, length, lam, theta_null) < broadside - 100
    theta = np.radians([1.0, 10.0, 45.0])
    beta = 2 * math.pi * length / lam * np.sin(theta)
    expected = 10 * np.log10(
        a * length**2 / (2 * lam) * (np.sin(beta) / beta) ** 2 * np.cos(theta) ** 2
    )
    np.testing.assert_allclose(cylinder_target_strength_db(a, length, lam, theta), expected)
    assert cylinder_target_strength_db(a, length, lam, math.pi / 2) < broadside - 200


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: lambert_backscatter_db(-0.1), r"lambert_backscatter_db: grazing_rad must be >= 0"),
        (lambda: lambert_backscatter_db(2.0), r"grazing_rad must be <= 1.5708"),
        (lambda: lambert_backscatter_db(0.5, np.nan), r"mu_db must be finite"),
        (lambda: chapman_harris_surface_backscatter_db(0.0, 5.0, 1e5), r"grazing_rad must be > 0"),
        (
            lambda: chapman_harris_surface_backscatter_db(0.3, 0.0, 1e5),
            r"wind_speed_mps must be > 0",
        ),
        (
            lambda: chapman_harris_surface_backscatter_db(0.3, 5.0, -1.0),
            r"frequency_hz must be > 0",
        ),
        (lambda: volume_backscatter_db(-1.0), r"volume_backscatter_db: depth_m must be >= 0 m"),
        (lambda: volume_backscatter_db(1.0, np.inf), r"sv_db must be finite"),
        (
            lambda: sphere_target_strength_db(0.0),
            r"sphere_target_strength_db: radius_m must be > 0",
        ),
        (lambda: cylinder_target_strength_db(0.1, 0.0, 0.01), r"length_m must be > 0 m"),
        (lambda: cylinder_target_strength_db(0.1, 1.0, 0.01, np.nan), r"off_broadside_rad"),
        (
            lambda: cylinder_broadside_target_strength_db(0.1, 1.0, -0.01),
            r"wavelength_m must be > 0",
        ),
        (lambda: cylinder_broadside_target_strength_db(-0.1, 1.0, 0.01), r"radius_m must be > 0"),
    ],
)
def test_errors(call: object, match: str) -> None:
    with pytest.raises(InputError, match=match):
        call()  # type: ignore[operator]
