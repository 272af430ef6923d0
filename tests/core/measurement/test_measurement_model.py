"""MeasurementModel: defaults, derived constants, and one test per validation error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fewbeam.errors import ConfigError
from fewbeam.measurement import (
    DEFAULT_MAX_ABS_LLR,
    LOGNORMAL_MEAN_OFFSET_DB,
    LOGNORMAL_SIGMA_DB,
    MeasurementModel,
)


def test_defaults() -> None:
    m = MeasurementModel()
    assert m.sensitivity_db == 7.0
    assert m.family == "exponential"
    assert m.saturation_db is None
    assert m.max_abs_llr == DEFAULT_MAX_ABS_LLR
    assert m.min_level_db < m.max_level_db


def test_lognormal_constants_closed_form() -> None:
    assert pytest.approx(math.pi / math.sqrt(6) * 10 / math.log(10)) == LOGNORMAL_SIGMA_DB
    assert round(LOGNORMAL_SIGMA_DB, 2) == 5.57
    assert round(LOGNORMAL_MEAN_OFFSET_DB, 3) == -2.507


def test_lognormal_constants_match_exponential_level_moments() -> None:
    # Statistical: the level of a unit-mean exponential intensity, by Monte Carlo.
    rng = np.random.default_rng(20240601)
    n = 400_000
    level = 10 * np.log10(rng.standard_exponential(n))
    se_mean = LOGNORMAL_SIGMA_DB / math.sqrt(n)
    assert abs(level.mean() - LOGNORMAL_MEAN_OFFSET_DB) < 5 * se_mean
    # The std of the sample std is about sigma * sqrt((kurtosis - 1) / (4 n)), kurtosis 5.4.
    assert abs(level.std() - LOGNORMAL_SIGMA_DB) < 5 * LOGNORMAL_SIGMA_DB * math.sqrt(4.4 / (4 * n))


def test_frozen() -> None:
    m = MeasurementModel()
    with pytest.raises(AttributeError):
        m.sensitivity_db = 3.0  # type: ignore[misc]


def test_numpy_scalars_accepted_and_converted() -> None:
    m = MeasurementModel(sensitivity_db=np.float32(4.0), saturation_db=np.int64(150))  # type: ignore[arg-type]
    assert type(m.sensitivity_db) is float
    assert m.sensitivity_db == 4.0
    assert type(m.saturation_db) is float


@pytest.mark.parametrize(
    ("kwargs", "key", "match"),
    [
        ({"sensitivity_db": -0.5}, "sensitivity_db", "must be >= 0 dB"),
        ({"sensitivity_db": math.nan}, "sensitivity_db", "must be finite"),
        ({"sensitivity_db": "7"}, "sensitivity_db", "must be a real number"),
        ({"sensitivity_db": True}, "sensitivity_db", "must be a real number"),
        ({"family": "rayleigh"}, "family", "must be 'exponential' or 'lognormal'"),
        ({"lognormal_sigma_db": 0.0}, "lognormal_sigma_db", "must be > 0 dB"),
        ({"lognormal_mean_offset_db": math.inf}, "lognormal_mean_offset_db", "must be finite"),
        ({"max_abs_llr": 0.0}, "max_abs_llr", "must be > 0 nats"),
        ({"min_level_db": 10.0, "max_level_db": 10.0}, "min_level_db", "must be below"),
        ({"max_level_db": math.inf}, "max_level_db", "must be finite"),
        ({"saturation_db": 400.0}, "saturation_db", r"must lie in \(min_level_db"),
        ({"saturation_db": -150.0}, "saturation_db", r"must lie in \(min_level_db"),
        ({"saturation_db": math.nan}, "saturation_db", "must be finite"),
    ],
)
def test_config_errors_name_the_field(kwargs: dict[str, object], key: str, match: str) -> None:
    with pytest.raises(ConfigError, match=f"^{key}: {match}") as info:
        MeasurementModel(**kwargs)  # type: ignore[arg-type]
    assert info.value.key == key
    assert isinstance(info.value, ValueError)
