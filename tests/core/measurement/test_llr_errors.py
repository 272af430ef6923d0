"""One pytest.raises per documented error of log_likelihood_ratio and posterior_log_odds."""

from __future__ import annotations

import numpy as np
import pytest

from fewbeam.errors import InputError
from fewbeam.measurement import MeasurementModel, log_likelihood_ratio, posterior_log_odds

M = MeasurementModel()
Z = np.full((2, 3), 60.0)


def test_level_not_2d() -> None:
    with pytest.raises(InputError, match=r"level_db must be a non-empty 2-D array"):
        log_likelihood_ratio(np.zeros(3), np.zeros(3), M)


def test_level_empty() -> None:
    with pytest.raises(InputError, match=r"level_db must be a non-empty 2-D array"):
        log_likelihood_ratio(np.zeros((2, 0)), np.zeros((2, 0)), M)


def test_level_not_numeric() -> None:
    with pytest.raises(InputError, match="level_db must be a numeric array"):
        log_likelihood_ratio([["a", "b"]], Z[:1, :2], M)


def test_level_complex() -> None:
    with pytest.raises(InputError, match="level_db must be real"):
        log_likelihood_ratio(Z + 1j, Z, M)


def test_background_shape() -> None:
    with pytest.raises(InputError, match=r"background_db must have the shape of level_db \(2, 3\)"):
        log_likelihood_ratio(Z, np.zeros((3, 2)), M)


def test_background_infinite() -> None:
    bg = Z.copy()
    bg[1, 2] = -np.inf
    with pytest.raises(InputError, match=r"background_db must be finite or NaN.*\(1, 2\)"):
        log_likelihood_ratio(Z, bg, M)


def test_sensitivity_shape() -> None:
    with pytest.raises(InputError, match=r"sensitivity_db must be a scalar, shape \(n_beams,\)"):
        log_likelihood_ratio(Z, Z, M, sensitivity_db=np.ones(3))


def test_sensitivity_negative() -> None:
    with pytest.raises(InputError, match=r"sensitivity_db must be finite and >= 0 dB.*\(1,\)"):
        log_likelihood_ratio(Z, Z, M, sensitivity_db=[4.0, -1.0])


def test_sensitivity_not_finite() -> None:
    with pytest.raises(InputError, match="sensitivity_db must be finite and >= 0 dB"):
        log_likelihood_ratio(Z, Z, M, sensitivity_db=np.nan)


def test_sensitivity_not_numeric() -> None:
    with pytest.raises(InputError, match="sensitivity_db must be numeric"):
        log_likelihood_ratio(Z, Z, M, sensitivity_db="high")


def test_posterior_clamps_inverted() -> None:
    with pytest.raises(InputError, match=r"min_log_odds .* must not exceed max_log_odds"):
        posterior_log_odds([0.0], [1.0], min_log_odds=2.0, max_log_odds=1.0)


def test_results_are_read_only() -> None:
    res = log_likelihood_ratio(Z, Z, M)
    with pytest.raises(ValueError, match="read-only"):
        res.llr[0, 0] = 1.0
