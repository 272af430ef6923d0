"""Absorption: Francois & Garrison (1982) Table IV, fresh water, Ainslie & McColm (1998)."""

from __future__ import annotations

import numpy as np
import pytest
from _acoustics_data import half_last_digit, read_rows
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam.acoustics import (
    absorption_ainslie_mccolm1998,
    absorption_francois_garrison1982,
    absorption_francois_garrison1982_terms,
)
from fewbeam.errors import InputError

TABLE_IV = read_rows("francois_garrison_1982_table_iv.csv")


@pytest.mark.parametrize(
    "row",
    TABLE_IV,
    ids=lambda r: f"{r['frequency_khz']}kHz-{r['temperature_c']}C-{r['salinity_ppt']}",
)
def test_table_iv_to_half_the_last_printed_digit(row: dict[str, str]) -> None:
    f_hz = float(row["frequency_khz"]) * 1e3
    t, s = float(row["temperature_c"]), float(row["salinity_ppt"])
    printed = row["absorption_db_per_km"]
    alpha = absorption_francois_garrison1982(f_hz, t, s, 0.0, ph=8.0)
    assert abs(alpha - float(printed)) <= half_last_digit(printed)


def test_table_iv_vectorised() -> None:
    f = np.array([float(r["frequency_khz"]) * 1e3 for r in TABLE_IV])
    t = np.array([float(r["temperature_c"]) for r in TABLE_IV])
    s = np.array([float(r["salinity_ppt"]) for r in TABLE_IV])
    out = absorption_francois_garrison1982(f, t, s, 0.0)
    assert out.shape == (len(TABLE_IV),)
    np.testing.assert_allclose(
        out, [absorption_francois_garrison1982(*args, 0.0) for args in zip(f, t, s, strict=True)]
    )


def test_fresh_water_is_the_pure_water_term() -> None:
    f = np.array([10e3, 100e3, 200e3, 1e6])
    for t in (4.0, 15.0, 20.0, 25.0):
        terms = absorption_francois_garrison1982_terms(f, t, 0.0, 10.0)
        assert np.all(terms.boric_acid_db_per_km == 0.0)
        assert np.all(terms.magnesium_sulphate_db_per_km == 0.0)
        np.testing.assert_array_equal(terms.total_db_per_km, terms.pure_water_db_per_km)
        np.testing.assert_array_equal(
            absorption_francois_garrison1982(f, t, 0.0, 10.0), terms.pure_water_db_per_km
        )


def test_pure_water_coefficient_switches_at_20c() -> None:
    # A3 by the paper's two polynomials, typed in again.
    def a3(t: float) -> float:
        if t <= 20.0:
            return 4.937e-4 - 2.59e-5 * t + 9.11e-7 * t**2 - 1.50e-8 * t**3
        return 3.964e-4 - 1.146e-5 * t + 1.45e-7 * t**2 - 6.5e-10 * t**3

    f_khz = 100.0
    for t in (10.0, 20.0, 20.5, 28.0):
        water = absorption_francois_garrison1982_terms(
            f_khz * 1e3, t, 35.0, 0.0
        ).pure_water_db_per_km
        assert water == pytest.approx(a3(t) * f_khz**2, rel=1e-12)


def test_terms_sum_to_total_and_zero_frequency() -> None:
    terms = absorption_francois_garrison1982_terms(50e3, 10.0, 35.0, 100.0, ph=7.9)
    assert terms.total_db_per_km == pytest.approx(
        terms.boric_acid_db_per_km + terms.magnesium_sulphate_db_per_km + terms.pure_water_db_per_km
    )
    assert absorption_francois_garrison1982(0.0, 10.0, 0.0, 0.0) == 0.0
    assert absorption_francois_garrison1982(0.0, 10.0, 35.0, 0.0) == 0.0


def test_ainslie_mccolm_within_ten_percent_of_francois_garrison_in_sea_water() -> None:
    f = np.geomspace(1e3, 1e6, 13)
    for t in (0.0, 10.0, 20.0):
        fg = absorption_francois_garrison1982(f, t, 35.0, 0.0)
        am = absorption_ainslie_mccolm1998(f, t, 35.0, 0.0)
        np.testing.assert_array_less(np.abs(am / fg - 1.0), 0.10)


def test_ainslie_mccolm_fresh_water_is_its_viscous_term() -> None:
    f_khz = 150.0
    t, z_m = 12.0, 20.0
    expected = 0.00049 * f_khz**2 * np.exp(-(t / 27.0 + z_m / 1e3 / 17.0))
    assert absorption_ainslie_mccolm1998(f_khz * 1e3, t, 0.0, z_m) == pytest.approx(expected)


@settings(max_examples=60, deadline=None)
@given(
    f1=st.floats(100.0, 1e6),
    f2=st.floats(100.0, 1e6),
    t=st.floats(-2.0, 30.0),
    s=st.floats(0.0, 40.0),
    z=st.floats(0.0, 6000.0),
    ph=st.floats(7.5, 8.5),
)
def test_absorption_increases_with_frequency(
    f1: float, f2: float, t: float, s: float, z: float, ph: float
) -> None:
    lo, hi = sorted((f1, f2))
    for fn in (absorption_francois_garrison1982, absorption_ainslie_mccolm1998):
        a_lo, a_hi = fn(lo, t, s, z, ph), fn(hi, t, s, z, ph)
        assert a_lo > 0.0
        assert a_hi >= a_lo


@pytest.mark.parametrize("fn", [absorption_francois_garrison1982, absorption_ainslie_mccolm1998])
@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((-1.0, 10.0, 35.0, 0.0), r"frequency_hz must be >= 0 Hz, got -1"),
        (([1e3, -2e3], 10.0, 35.0, 0.0), r"got -2000 \(the smallest value\)"),
        ((1e3, 70.0, 35.0, 0.0), r"temperature_c must be <= 60"),
        ((1e3, 10.0, -1.0, 0.0), r"salinity_ppt must be >= 0 ppt"),
        ((1e3, 10.0, 35.0, -3.0), r"depth_m must be >= 0 m"),
        ((1e3, 10.0, 35.0, 0.0, 15.0), r"ph must be <= 14"),
        ((np.inf, 10.0, 35.0, 0.0), r"frequency_hz must be finite"),
    ],
)
def test_errors(fn: object, args: tuple[object, ...], match: str) -> None:
    with pytest.raises(InputError, match=match):
        fn(*args)  # type: ignore[operator]
