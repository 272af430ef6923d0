"""Spreading, transmission loss, resolution and the sonar equation terms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam.acoustics import (
    combine_levels_db,
    echo_level_db,
    ensonified_area_m2,
    ensonified_volume_m3,
    noise_level_db,
    pulse_length_for_bin_s,
    range_resolution_m,
    reverberation_level_db,
    signal_excess_db,
    spherical_spreading_loss_db,
    transmission_loss_db,
    two_way_transmission_loss_db,
    wavelength_m,
    wavenumber_rad_per_m,
)
from fewbeam.errors import InputError


def test_spreading_and_transmission_loss() -> None:
    r = np.array([0.0, 0.5, 1.0, 10.0, 50.0])
    np.testing.assert_allclose(spherical_spreading_loss_db(r), [0, 0, 0, 20, 20 * math.log10(50)])
    alpha = 0.03  # dB/m
    tl = transmission_loss_db(r, alpha)
    np.testing.assert_allclose(tl, spherical_spreading_loss_db(r) + alpha * r)
    np.testing.assert_allclose(two_way_transmission_loss_db(r, alpha), 2 * tl)
    assert transmission_loss_db(r[:, None], [0.0, 0.1]).shape == (5, 2)


@settings(max_examples=50, deadline=None)
@given(r1=st.floats(0.0, 1e4), r2=st.floats(0.0, 1e4), alpha=st.floats(0.0, 1.0))
def test_transmission_loss_never_decreases_with_range(r1: float, r2: float, alpha: float) -> None:
    lo, hi = sorted((r1, r2))
    assert transmission_loss_db(hi, alpha) >= transmission_loss_db(lo, alpha) >= 0.0


def test_resolution_wavelength_wavenumber() -> None:
    assert range_resolution_m(2e-4, 1500.0) == pytest.approx(0.15)
    bin_m = 50.0 / 219
    assert range_resolution_m(pulse_length_for_bin_s(bin_m, 1447.0), 1447.0) == pytest.approx(bin_m)
    assert wavelength_m(200e3, 1500.0) == pytest.approx(0.0075)
    assert wavenumber_rad_per_m(200e3, 1500.0) * wavelength_m(200e3, 1500.0) == pytest.approx(
        2 * math.pi
    )
    assert range_resolution_m([1e-4, 2e-4], [[1450.0], [1500.0]]).shape == (2, 2)


def test_sonar_equation_terms() -> None:
    assert echo_level_db(210.0, 35.0, -20.0) == pytest.approx(120.0)
    assert noise_level_db(30.0, 1e4, 20.0) == pytest.approx(50.0)
    assert reverberation_level_db(210.0, 70.0, -27.0, 100.0) == pytest.approx(133.0)
    assert signal_excess_db(120.0, 50.0, 10.0) == pytest.approx(60.0)
    # Equal noise and reverberation raise the background by 3.01 dB.
    assert signal_excess_db(120.0, 50.0, 10.0, 50.0) == pytest.approx(60.0 - 10 * math.log10(2))
    assert echo_level_db(np.array([200.0, 210.0]), np.array([[30.0], [40.0]]), -20.0).shape == (
        2,
        2,
    )


def test_combine_levels() -> None:
    assert combine_levels_db(60.0) == pytest.approx(60.0)
    assert combine_levels_db(60.0, 60.0, 60.0) == pytest.approx(60.0 + 10 * math.log10(3))
    assert combine_levels_db(-np.inf, -np.inf) == -np.inf
    # Large levels do not overflow.
    assert combine_levels_db(4000.0, 4000.0) == pytest.approx(4000.0 + 10 * math.log10(2))
    out = combine_levels_db(np.array([10.0, 20.0]), np.array([[10.0], [-np.inf]]))
    np.testing.assert_allclose(out, [[13.0103, 20.4139], [10.0, 20.0]], atol=1e-4)


def test_ensonified_area_and_volume() -> None:
    r, tau, c = 20.0, 3e-4, 1450.0
    assert ensonified_volume_m3(r, tau, c, 0.02) == pytest.approx(0.02 * r**2 * c * tau / 2)
    assert ensonified_area_m2(r, tau, c, 0.1, math.radians(60.0)) == pytest.approx(
        0.1 * r * c * tau / (2 * 0.5)
    )
    assert ensonified_area_m2([10.0, 20.0], tau, c, 0.1, 0.0).shape == (2,)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (
            lambda: spherical_spreading_loss_db(-1.0),
            r"spherical_spreading_loss_db: range_m must be >= 0",
        ),
        (lambda: transmission_loss_db(-1.0, 0.0), r"transmission_loss_db: range_m must be >= 0 m"),
        (lambda: transmission_loss_db(1.0, -0.1), r"absorption_db_per_m must be >= 0"),
        (lambda: two_way_transmission_loss_db([1.0, -1.0], 0.0), r"range_m must be >= 0 m, got -1"),
        (lambda: two_way_transmission_loss_db(1.0, np.nan), r"absorption_db_per_m must be finite"),
        (
            lambda: range_resolution_m(0.0, 1500.0),
            r"range_resolution_m: pulse_length_s must be > 0",
        ),
        (lambda: range_resolution_m(1e-4, 0.0), r"sound_speed_mps must be > 0 m/s"),
        (lambda: pulse_length_for_bin_s(0.0, 1500.0), r"bin_length_m must be > 0 m"),
        (lambda: pulse_length_for_bin_s(0.2, -1.0), r"pulse_length_for_bin_s: sound_speed_mps"),
        (lambda: wavelength_m(0.0, 1500.0), r"wavelength_m: frequency_hz must be > 0"),
        (lambda: wavelength_m(1e3, 0.0), r"wavelength_m: sound_speed_mps must be > 0"),
        (lambda: wavenumber_rad_per_m(-1.0, 1500.0), r"wavenumber_rad_per_m: frequency_hz"),
        (lambda: wavenumber_rad_per_m(1.0, np.inf), r"wavenumber_rad_per_m: sound_speed_mps"),
        (lambda: echo_level_db(np.nan, 1.0, 1.0), r"echo_level_db: source_level_db must be finite"),
        (lambda: noise_level_db(30.0, -1.0, 0.0), r"noise_level_db: bandwidth_hz must be > 0"),
        (lambda: reverberation_level_db(200.0, 60.0, -30.0, 0.0), r"ensonified_area_or_volume"),
        (lambda: combine_levels_db(), r"needs at least one level"),
        (lambda: combine_levels_db(1.0, np.inf), r"level 1 must be finite or -inf"),
        (lambda: signal_excess_db(1.0, np.nan, 1.0), r"signal_excess_db: noise_level_db must be"),
        (lambda: ensonified_volume_m3(0.0, 1e-4, 1500.0, 0.1), r"ensonified_volume_m3: range_m"),
        (lambda: ensonified_area_m2(1.0, 1e-4, 1500.0, 0.1, math.pi / 2), r"grazing_rad must be <"),
    ],
)
def test_errors(call: object, match: str) -> None:
    with pytest.raises(InputError, match=match):
        call()  # type: ignore[operator]
