"""Ping and NavState validate at construction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fewbeam import NavState, NavStateError, Ping, PingError


def test_ping_copies_and_freezes() -> None:
    raw = np.zeros((9, 219), dtype=np.float32)
    p = Ping(1, raw)
    raw[0, 0] = 99.0
    assert p.level_db[0, 0] == 0.0
    assert p.level_db.dtype == np.float64
    assert not p.level_db.flags.writeable
    assert isinstance(p.t_s, float)


def test_ping_keeps_nan_as_missing() -> None:
    lv = np.full((2, 3), 80.0)
    lv[1, 2] = np.nan
    assert np.isnan(Ping(0.0, lv).level_db[1, 2])


@pytest.mark.parametrize(
    ("t", "levels", "match"),
    [
        (math.nan, np.zeros((2, 2)), "t_s must be finite"),
        ("0", np.zeros((2, 2)), "t_s must be a real number"),
        (True, np.zeros((2, 2)), "t_s must be a real number"),
        (0.0, np.zeros(5), r"must be 2-D \(n_beams, n_bins\), got shape \(5,\)"),
        (0.0, np.zeros((0, 4)), "must not be empty"),
        (0.0, [["a", "b"]], "must be a numeric array"),
        (0.0, np.ones((2, 2)) * 1j, "must be real"),
    ],
)
def test_ping_errors(t: object, levels: object, match: str) -> None:
    with pytest.raises(PingError, match=match):
        Ping(t, levels)  # type: ignore[arg-type]


def test_navstate_unknown_fields_are_none() -> None:
    n = NavState(t_s=2.0, speed_mps=1)
    assert n.speed_mps == 1.0
    assert isinstance(n.speed_mps, float)
    assert n.depth_m is None


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"t_s": None}, "t_s is required"),
        ({"t_s": 0.0, "speed_mps": "fast"}, "speed_mps must be a real number or None"),
        ({"t_s": 0.0, "depth_m": math.inf}, "depth_m must be finite"),
        ({"t_s": 0.0, "speed_std_mps": -0.1}, "speed_std_mps is a standard deviation"),
    ],
)
def test_navstate_errors(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(NavStateError, match=match):
        NavState(**kwargs)  # type: ignore[arg-type]


def test_negative_speed_is_allowed_here() -> None:
    # Plausibility is the avoider's job; a vehicle can back up.
    assert NavState(t_s=0.0, speed_mps=-0.2).speed_mps == -0.2
