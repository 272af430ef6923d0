"""Slow per-cell oracles of the log-likelihood ratio and of the Bayes update.

The oracle writes each hypothesis's density (or survival probability, for a saturated
sample) with scipy.stats, cell by cell, and applies Bayes' rule to probabilities,
``p' = p L1 / (p L1 + (1 - p) L0)``; the vectorised code works in log-odds.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from scipy import stats

from fewbeam.measurement import (
    Family,
    MeasurementModel,
    log_likelihood_ratio,
    posterior_log_odds,
)

FloatArray = npt.NDArray[np.float64]


def oracle_cell(z: float, mu0: float, delta: float, model: MeasurementModel) -> tuple[str, float]:
    """Status and uncapped log-likelihood ratio of one sample, the obvious way."""
    if math.isnan(z):
        return "missing", 0.0
    if not (model.min_level_db <= z <= model.max_level_db):
        return "out_of_range", 0.0
    if math.isnan(mu0):
        return "no_background", 0.0
    saturated = model.saturation_db is not None and z >= model.saturation_db
    if model.family == "exponential":
        m0 = 10 ** (mu0 / 10)
        m1 = m0 * 10 ** (delta / 10)
        if saturated:
            assert model.saturation_db is not None
            i_sat = 10 ** (model.saturation_db / 10)
            ll1 = stats.expon.logsf(i_sat, scale=m1)
            ll0 = stats.expon.logsf(i_sat, scale=m0)
        else:
            intensity = 10 ** (z / 10)
            ll1 = stats.expon.logpdf(intensity, scale=m1)
            ll0 = stats.expon.logpdf(intensity, scale=m0)
    else:
        s = model.lognormal_sigma_db
        mean0 = mu0 + model.lognormal_mean_offset_db
        if saturated:
            ll1 = stats.norm.logsf(model.saturation_db, mean0 + delta, s)
            ll0 = stats.norm.logsf(model.saturation_db, mean0, s)
        else:
            ll1 = stats.norm.logpdf(z, mean0 + delta, s)
            ll0 = stats.norm.logpdf(z, mean0, s)
    return ("saturated" if saturated else "valid"), float(ll1 - ll0)


def random_case(rng: np.random.Generator, shape: tuple[int, int]) -> tuple[FloatArray, FloatArray]:
    z = rng.uniform(30.0, 100.0, shape)
    mu0 = rng.uniform(45.0, 75.0, shape)
    u = rng.uniform(size=shape)
    z[u < 0.10] = np.nan
    z[(u >= 0.10) & (u < 0.13)] = np.inf
    z[(u >= 0.13) & (u < 0.15)] = -np.inf
    z[(u >= 0.15) & (u < 0.18)] = -999.0
    z[(u >= 0.18) & (u < 0.22)] = rng.uniform(88.0, 100.0, int(((u >= 0.18) & (u < 0.22)).sum()))
    mu0[rng.uniform(size=shape) < 0.05] = np.nan
    return z, mu0


@pytest.mark.parametrize("family", ["exponential", "lognormal"])
@pytest.mark.parametrize("sensitivity_kind", ["model", "scalar", "per_beam", "per_cell"])
@pytest.mark.parametrize("seed", range(6))
def test_llr_matches_oracle(family: Family, sensitivity_kind: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(1, 5)), int(rng.integers(1, 12)))
    z, mu0 = random_case(rng, shape)
    model = MeasurementModel(sensitivity_db=7.0, family=family, saturation_db=88.0)
    override: FloatArray | float | None
    if sensitivity_kind == "model":
        override, delta = None, np.full(shape, 7.0)
    elif sensitivity_kind == "scalar":
        override = float(rng.uniform(0, 12))
        delta = np.full(shape, override)
    elif sensitivity_kind == "per_beam":
        override = rng.uniform(0, 12, shape[0])
        delta = np.repeat(override[:, None], shape[1], axis=1)
    else:
        override = rng.uniform(0, 12, shape)
        delta = override
    res = log_likelihood_ratio(z, mu0, model, sensitivity_db=override)
    for b in range(shape[0]):
        for i in range(shape[1]):
            status, llr = oracle_cell(z[b, i], mu0[b, i], delta[b, i], model)
            expected = min(max(llr, -model.max_abs_llr), model.max_abs_llr)
            assert res.llr[b, i] == pytest.approx(expected, rel=1e-9, abs=1e-9), (b, i, status)
            assert res.missing[b, i] == (status == "missing")
            assert res.out_of_range[b, i] == (status == "out_of_range")
            assert res.no_background[b, i] == (status == "no_background")
            assert res.saturated[b, i] == (status == "saturated")
            assert res.valid[b, i] == (status in ("valid", "saturated"))
    assert res.n_valid + res.n_missing + res.n_out_of_range + res.n_no_background == z.size
    assert res.n_saturated == int(res.saturated.sum())


def test_oracle_cases_exercise_every_status_and_the_cap() -> None:
    # Guard against an oracle test that passes because a branch is never reached.
    seen: set[str] = set()
    capped = 0
    model = MeasurementModel(saturation_db=88.0)
    for seed in range(6):
        rng = np.random.default_rng(seed)
        shape = (int(rng.integers(1, 5)), int(rng.integers(1, 12)))
        z, mu0 = random_case(rng, shape)
        for b in range(shape[0]):
            for i in range(shape[1]):
                status, llr = oracle_cell(z[b, i], mu0[b, i], 7.0, model)
                seen.add(status)
                capped += abs(llr) > model.max_abs_llr
    assert seen == {"missing", "out_of_range", "no_background", "saturated", "valid"}
    assert capped > 0


def bayes_loop(
    p: FloatArray, pings: list[FloatArray], mu0: FloatArray, model: MeasurementModel
) -> FloatArray:
    """p' = p L1 / (p L1 + (1 - p) L0), ping after ping, cell by cell."""
    out = p.copy()
    for z in pings:
        for b in range(z.shape[0]):
            for i in range(z.shape[1]):
                status, llr = oracle_cell(z[b, i], mu0[b, i], model.sensitivity_db, model)
                if status not in ("valid", "saturated"):
                    continue
                # Likelihoods up to a common factor (their ratio is what Bayes uses).
                l1, l0 = (math.exp(llr), 1.0) if llr < 0 else (1.0, math.exp(-llr))
                q = out[b, i]
                out[b, i] = q * l1 / (q * l1 + (1 - q) * l0)
    return out


@pytest.mark.parametrize("family", ["exponential", "lognormal"])
@pytest.mark.parametrize("seed", range(4))
def test_bayes_update_matches_loop(family: Family, seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    shape = (3, 8)
    # A cap far away, so the loop's uncapped likelihoods are the model's.
    model = MeasurementModel(sensitivity_db=4.0, family=family, saturation_db=75.0, max_abs_llr=1e3)
    mu0 = rng.uniform(55.0, 65.0, shape)
    p0 = rng.uniform(0.01, 0.99, shape)
    pings = []
    for _ in range(3):
        z = rng.uniform(50.0, 80.0, shape)
        z[rng.uniform(size=shape) < 0.15] = np.nan
        pings.append(z)
    expected = bayes_loop(p0, pings, mu0, model)
    lo = np.log(p0 / (1 - p0))
    for z in pings:
        lo = posterior_log_odds(lo, log_likelihood_ratio(z, mu0, model).llr)
    np.testing.assert_allclose(1 / (1 + np.exp(-lo)), expected, rtol=1e-10, atol=1e-12)
    assert not np.allclose(expected, p0)  # the pings did carry information
