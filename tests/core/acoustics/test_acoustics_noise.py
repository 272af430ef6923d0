"""Ambient noise: Coates (1990) four-term fit against ns-3, thermal noise, band levels."""

from __future__ import annotations

import numpy as np
import pytest
from _acoustics_data import read_rows
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam.acoustics import (
    ambient_noise_coates1990,
    ambient_noise_coates1990_terms,
    noise_level_in_band_db,
    thermal_noise_db,
)
from fewbeam.errors import InputError

ROWS = read_rows("ambient_noise_coates_1990.csv")
TERMS = ("turbulence_db", "shipping_db", "wind_db", "thermal_db", "total_db")


@pytest.mark.parametrize(
    "row", ROWS, ids=lambda r: f"{r['frequency_khz']}kHz-w{r['wind_speed_mps']}"
)
def test_coates_terms_and_total_match_ns3(row: dict[str, str]) -> None:
    f_hz = float(row["frequency_khz"]) * 1e3
    w, s = float(row["wind_speed_mps"]), float(row["shipping"])
    terms = ambient_noise_coates1990_terms(f_hz, w, s)
    for name in TERMS:
        assert abs(getattr(terms, name) - float(row[name])) <= 0.01, name
    assert abs(ambient_noise_coates1990(f_hz, w, s) - float(row["total_db"])) <= 0.01


def test_terms_are_a_frozen_named_tuple_that_power_sums() -> None:
    terms = ambient_noise_coates1990_terms(np.array([1e3, 50e3]), np.array([[0.0], [10.0]]), 0.5)
    assert terms._fields == TERMS
    for value in terms:
        assert value.shape == (2, 2)
    parts = np.stack(terms[:4])
    np.testing.assert_allclose(terms.total_db, 10 * np.log10(np.sum(10 ** (parts / 10), axis=0)))
    with pytest.raises(AttributeError):
        terms.total_db = 0.0  # type: ignore[misc]
    np.testing.assert_array_equal(thermal_noise_db(np.array([1e3, 50e3])), terms.thermal_db[0])


def test_thermal_noise_is_mellen() -> None:
    f = np.array([10e3, 200e3, 1e6])
    np.testing.assert_allclose(thermal_noise_db(f), -75.0 + 20.0 * np.log10(f))


@settings(max_examples=50, deadline=None)
@given(f=st.floats(1.0, 1e6), w1=st.floats(0.0, 30.0), w2=st.floats(0.0, 30.0), s=st.floats(0, 1))
def test_total_dominates_terms_and_grows_with_wind(
    f: float, w1: float, w2: float, s: float
) -> None:
    lo, hi = sorted((w1, w2))
    terms = ambient_noise_coates1990_terms(f, lo, s)
    assert terms.total_db >= max(terms[:4]) - 1e-12
    assert terms.total_db <= max(terms[:4]) + 10 * np.log10(4.0) + 1e-12
    assert ambient_noise_coates1990(f, hi, s) >= terms.total_db


def test_band_level() -> None:
    assert noise_level_in_band_db(30.0, 1.0) == 30.0
    np.testing.assert_allclose(noise_level_in_band_db([30.0, 40.0], 1e4), [70.0, 80.0])


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: ambient_noise_coates1990(0.0, 5.0, 0.5), r"ambient_noise_coates1990_terms: freq"),
        (lambda: ambient_noise_coates1990(-1e3, 5.0, 0.5), r"frequency_hz must be > 0 Hz"),
        (lambda: ambient_noise_coates1990(1e3, -5.0, 0.5), r"wind_speed_mps must be >= 0 m/s"),
        (lambda: ambient_noise_coates1990_terms(1e3, 5.0, 1.5), r"shipping must be <= 1"),
        (lambda: thermal_noise_db(0.0), r"thermal_noise_db: frequency_hz must be > 0"),
        (lambda: noise_level_in_band_db(30.0, 0.0), r"bandwidth_hz must be > 0 Hz"),
        (lambda: noise_level_in_band_db(np.nan, 1.0), r"spectral_density_db must be finite"),
    ],
)
def test_errors(call: object, match: str) -> None:
    with pytest.raises(InputError, match=match):
        call()  # type: ignore[operator]
