"""Sound speed: Medwin (1975) as printed, UNESCO (Chen-Millero) against seawater.svel."""

from __future__ import annotations

import numpy as np
import pytest
from _acoustics_data import constant, read_rows
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam.acoustics import (
    pressure_dbar_from_depth,
    sound_speed_medwin1975,
    sound_speed_unesco,
)
from fewbeam.errors import InputError

ROWS = read_rows("sound_speed_check_values.csv")


def medwin_as_printed(t: float, s: float, z: float) -> float:
    """Medwin's formula typed in again term by term, in plain Python floats."""
    return (
        1449.2
        + 4.6 * t
        - 0.055 * t * t
        + 0.00029 * t * t * t
        + (1.34 - 0.010 * t) * (s - 35.0)
        + 0.016 * z
    )


@pytest.mark.parametrize("row", ROWS, ids=lambda r: f"T{r['temperature_c']}S{r['salinity_ppt']}")
def test_medwin_matches_csv_and_formula(row: dict[str, str]) -> None:
    t, s, z = (float(row[k]) for k in ("temperature_c", "salinity_ppt", "depth_m"))
    c = sound_speed_medwin1975(t, s, z)
    assert c == pytest.approx(medwin_as_printed(t, s, z), abs=1e-6)
    assert abs(c - float(row["medwin_1975"])) <= 0.005  # printed to 2 decimals
    assert abs(c - float(row["reference_unesco"])) < 1.0


@pytest.mark.parametrize("row", ROWS, ids=lambda r: f"T{r['temperature_c']}S{r['salinity_ppt']}")
def test_unesco_matches_seawater_svel(row: dict[str, str]) -> None:
    t, s, z = (float(row[k]) for k in ("temperature_c", "salinity_ppt", "depth_m"))
    # The CSV's reference was computed at p = z dbar.
    assert abs(sound_speed_unesco(t, s, z) - float(row["reference_unesco"])) < 0.05


def test_unesco_check_value_of_fofonoff_millard() -> None:
    value, tol = constant("unesco_check_value_mps")
    assert abs(sound_speed_unesco(40.0 / 1.00024, 40.0, 10000.0) - value) <= tol


def test_unesco_pure_water_is_accurate() -> None:
    value, tol = constant("pure_water_20c_mps")
    assert abs(sound_speed_unesco(20.0, 0.0, 0.0) - value) <= tol


def test_vectorised_equals_scalar_loop_and_shapes() -> None:
    t = np.array([[2.0], [12.0]])
    s = np.array([0.0, 20.0, 35.0])
    z = 15.0
    for fn in (sound_speed_medwin1975, sound_speed_unesco):
        out = fn(t, s, z)
        assert out.shape == (2, 3)
        loop = [[fn(float(ti), float(si), z) for si in s] for ti in t[:, 0]]
        np.testing.assert_allclose(out, loop, rtol=0, atol=1e-12)
    assert isinstance(sound_speed_medwin1975(4.0, 0.0, 0.0), float)


def test_saunders_pressure() -> None:
    assert pressure_dbar_from_depth(0.0) == 0.0
    # About 1 % more dbar than metres in the upper ocean (Saunders 1981, Fig. 1).
    p = pressure_dbar_from_depth(np.array([10.0, 1000.0, 5000.0]))
    assert p.shape == (3,)
    assert np.all(p / np.array([10.0, 1000.0, 5000.0]) > 1.005)
    assert np.all(p / np.array([10.0, 1000.0, 5000.0]) < 1.025)
    # Gravity grows toward the poles, so the same depth is more pressure there.
    assert pressure_dbar_from_depth(1000.0, np.pi / 2) > pressure_dbar_from_depth(1000.0, 0.0)


@settings(max_examples=50, deadline=None)
@given(
    t=st.floats(0.0, 30.0),
    s=st.floats(0.0, 40.0),
    z=st.floats(0.0, 500.0),
)
def test_unesco_and_medwin_agree_and_increase_with_depth(t: float, s: float, z: float) -> None:
    p = pressure_dbar_from_depth(z)
    unesco = sound_speed_unesco(t, s, p)
    assert abs(sound_speed_medwin1975(t, s, z) - unesco) < 1.5
    assert sound_speed_unesco(t, s, p + 10.0) > unesco


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: sound_speed_medwin1975(10.0, -1.0, 0.0), r"sound_speed_medwin1975: salinity_ppt"),
        (lambda: sound_speed_medwin1975(10.0, 0.0, -1.0), r"depth_m must be >= 0 m, got -1"),
        (lambda: sound_speed_medwin1975(np.nan, 0.0, 0.0), r"temperature_c must be finite"),
        (lambda: sound_speed_unesco(10.0, 0.0, -5.0), r"sound_speed_unesco: pressure_dbar"),
        (lambda: sound_speed_unesco(10.0, -2.0, 5.0), r"sound_speed_unesco: salinity_ppt"),
        (lambda: sound_speed_unesco("warm", 0.0, 5.0), r"temperature_c must be a real number"),
        (lambda: pressure_dbar_from_depth(-1.0), r"pressure_dbar_from_depth: depth_m"),
        (lambda: pressure_dbar_from_depth(1.0, 2.0), r"latitude_rad must be <= 1.5708"),
    ],
)
def test_errors(call: object, match: str) -> None:
    with pytest.raises(InputError, match=match):
        call()  # type: ignore[operator]
