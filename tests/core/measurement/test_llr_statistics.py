"""Seeded Monte Carlo: the mean LLR is -KL(H0||H1) under H0 and +KL(H1||H0) under H1."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fewbeam.measurement import MeasurementModel, draw_levels, log_likelihood_ratio

N = 60_000


def kl_exponential(m_a: float, m_b: float) -> float:
    """KL(Exp(mean m_a) || Exp(mean m_b)) = ln(m_b/m_a) + m_a/m_b - 1."""
    return math.log(m_b / m_a) + m_a / m_b - 1.0


def mean_and_se(x: np.ndarray) -> tuple[float, float]:
    return float(x.mean()), float(x.std(ddof=1) / math.sqrt(x.size))


@pytest.mark.parametrize("delta", [4.0, 7.0, 10.0])
def test_exponential_mean_llr_is_kl(delta: float) -> None:
    rng = np.random.default_rng(int(delta * 1000))
    mu0 = 62.0
    m0, m1 = 10 ** (mu0 / 10), 10 ** ((mu0 + delta) / 10)
    # An inactive cap, so the analytic KL applies exactly.
    model = MeasurementModel(sensitivity_db=delta, max_abs_llr=1e3)
    bg = np.full((6, N // 6), mu0)
    h0 = log_likelihood_ratio(draw_levels(bg, rng), bg, model).llr
    h1 = log_likelihood_ratio(draw_levels(bg + delta, rng), bg, model).llr
    mean0, se0 = mean_and_se(h0)
    mean1, se1 = mean_and_se(h1)
    assert abs(mean0 - (-kl_exponential(m0, m1))) < 4 * se0
    assert abs(mean1 - kl_exponential(m1, m0)) < 4 * se1
    assert mean0 < 0 < mean1


@pytest.mark.parametrize("delta", [4.0, 10.0])
def test_lognormal_mean_llr_is_kl(delta: float) -> None:
    rng = np.random.default_rng(int(delta * 77))
    model = MeasurementModel(sensitivity_db=delta, family="lognormal", max_abs_llr=1e3)
    kl = delta**2 / (2 * model.lognormal_sigma_db**2)  # equal-variance Gaussians
    bg = np.full((4, N // 4), 55.0)
    h0 = log_likelihood_ratio(draw_levels(bg, rng, "lognormal"), bg, model).llr
    h1 = log_likelihood_ratio(draw_levels(bg + delta, rng, "lognormal"), bg, model).llr
    mean0, se0 = mean_and_se(h0)
    mean1, se1 = mean_and_se(h1)
    assert abs(mean0 + kl) < 4 * se0
    assert abs(mean1 - kl) < 4 * se1


def test_default_cap_keeps_the_sign_of_the_evidence() -> None:
    rng = np.random.default_rng(5)
    model = MeasurementModel(sensitivity_db=4.0)
    bg = np.full((4, N // 4), 60.0)
    h0 = log_likelihood_ratio(draw_levels(bg, rng), bg, model).llr
    h1 = log_likelihood_ratio(draw_levels(bg + 4.0, rng), bg, model).llr
    assert h0.mean() < 0 < h1.mean()
    assert h1.max() == model.max_abs_llr  # the cap is reached under H1 at Delta = 4 dB


def test_saturated_exponential_llr_is_censored_closed_form() -> None:
    model = MeasurementModel(sensitivity_db=7.0, saturation_db=70.0)
    res = log_likelihood_ratio([[70.0, 90.0, 69.0]], [[62.0, 62.0, 62.0]], model)
    x_sat = 10 ** ((70.0 - 62.0) / 10)
    gain = 1 - 10 ** (-0.7)
    assert res.saturated.tolist() == [[True, True, False]]
    np.testing.assert_allclose(res.llr[0, :2], x_sat * gain, rtol=1e-12)
    # Censoring at the saturation level weighs more than a sample exactly at it.
    assert res.llr[0, 0] > x_sat * gain - math.log(10**0.7)
