"""The statistical echo model draw_levels."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fewbeam.errors import InputError
from fewbeam.measurement import LOGNORMAL_MEAN_OFFSET_DB, LOGNORMAL_SIGMA_DB, draw_levels


def test_exponential_mean_intensity_and_shape() -> None:
    rng = np.random.default_rng(7)
    expected = np.array([[50.0, 60.0], [70.0, 80.0]])
    z = draw_levels(np.broadcast_to(expected, (50_000, 2, 2)), rng)
    assert z.shape == (50_000, 2, 2)
    intensity = 10 ** (z / 10) / 10 ** (expected / 10)
    # Unit-mean exponential: mean 1, std 1; 5 standard errors.
    assert np.all(np.abs(intensity.mean(axis=0) - 1.0) < 5 / math.sqrt(50_000))
    # Exponential: P(I > m) = 1/e.
    frac = (intensity > 1.0).mean(axis=0)
    assert np.all(np.abs(frac - math.exp(-1)) < 5 * math.sqrt(0.25 / 50_000))


def test_lognormal_moments() -> None:
    rng = np.random.default_rng(8)
    z = draw_levels(np.full(100_000, 60.0), rng, "lognormal")
    se = LOGNORMAL_SIGMA_DB / math.sqrt(z.size)
    assert abs(z.mean() - (60.0 + LOGNORMAL_MEAN_OFFSET_DB)) < 5 * se
    assert abs(z.std() - LOGNORMAL_SIGMA_DB) < 0.05
    z2 = draw_levels(
        np.full(100_000, 60.0), rng, "lognormal", lognormal_sigma_db=2.0, lognormal_mean_offset_db=0
    )
    assert abs(z2.mean() - 60.0) < 0.05
    assert abs(z2.std() - 2.0) < 0.05


def test_same_seed_same_draws_and_nan_passthrough() -> None:
    e = np.array([60.0, np.nan, 70.0])
    a = draw_levels(e, np.random.default_rng(3))
    b = draw_levels(e, np.random.default_rng(3))
    np.testing.assert_array_equal(a, b)
    assert np.isnan(a[1])
    assert np.all(np.isfinite(a[[0, 2]]))


def test_errors() -> None:
    with pytest.raises(InputError, match=r"rng must be a numpy\.random\.Generator"):
        draw_levels([60.0], 42)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="family must be 'exponential' or 'lognormal'"):
        draw_levels([60.0], np.random.default_rng(0), "gamma")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="lognormal_sigma_db must be finite and > 0"):
        draw_levels([60.0], np.random.default_rng(0), "lognormal", lognormal_sigma_db=-1.0)
