"""Adaptive sensitivity (fewbeam.measurement._adaptive): the analytic rate against Monte
Carlo, the inverse, the rate held on background-only data, robustness to echoes, errors,
and the avoider setting. Onboard core: numpy and scipy only (runs in the min-version env)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam import Avoider, AvoiderConfig, NavState, Ping, SonarGeometry
from fewbeam.errors import ConfigError, InputError
from fewbeam.measurement import BackgroundEstimator, MeasurementModel, log_likelihood_ratio
from fewbeam.measurement._adaptive import (
    AdaptiveSensitivity,
    evidence_rate,
    sensitivity_for_rate,
)

N_BEAMS, N_BINS = 9, 219


CASES = [(4.0, 1.0, 1.0), (7.0, 1.0, 1.0), (10.0, 0.5, 1.5), (7.0, 2.0, 1.2)]


@pytest.mark.parametrize(("delta", "shape", "mean"), CASES)
def test_evidence_rate_matches_monte_carlo(delta: float, shape: float, mean: float) -> None:
    rng = np.random.default_rng(7)
    n, draws = 10, 200_000
    r = 10 ** (delta / 10)
    x = rng.gamma(shape, mean / shape, (draws, n))
    llr_sum = (-math.log(r) + (1 - 1 / r) * x).sum(axis=1)
    p_mc = float(np.mean(llr_sum > 0))
    p = float(evidence_rate(delta, n, shape=shape, mean_ratio=mean))
    assert abs(p_mc - p) <= 5 * math.sqrt(p * (1 - p) / draws) + 1e-5


@settings(max_examples=40, deadline=None)
@given(
    rate=st.floats(1e-4, 0.05),
    shape=st.floats(0.3, 5.0),
    mean=st.floats(0.7, 2.0),
    n=st.integers(1, 30),
)
def test_sensitivity_for_rate_inverts_the_rate(
    rate: float, shape: float, mean: float, n: int
) -> None:
    delta = float(
        sensitivity_for_rate(rate, n, shape=shape, mean_ratio=mean, min_db=0.01, max_db=59.0)
    )
    if 0.02 < delta < 58.9:
        got = float(evidence_rate(delta, n, shape=shape, mean_ratio=mean))
        assert got == pytest.approx(rate, rel=2e-3)


def test_sensitivity_rises_with_noise_and_falls_with_the_rate() -> None:
    base = float(sensitivity_for_rate(5e-3))
    assert float(sensitivity_for_rate(5e-3, mean_ratio=1.5)) > base
    assert float(sensitivity_for_rate(5e-3, shape=0.5)) > base
    assert float(sensitivity_for_rate(5e-2)) < base


def _realised_rate(
    *, offset_db: float = 0.0, shape: float = 1.0, fixed_db: float | None = None, seed: int = 0
) -> tuple[float, float]:
    """Fraction of 10-ping windows of one bin whose summed LLR is positive, at the Δ in use.

    The background is estimated from the data (as in the avoider) unless ``offset_db`` is
    set, in which case the true background is ``offset_db`` above the one given (noise
    that the estimate has not caught up with).
    """
    rng = np.random.default_rng(seed)
    mu = np.broadcast_to(60 + 15 * np.exp(-np.arange(N_BINS) * 0.228 / 4), (N_BEAMS, N_BINS))
    adaptive = AdaptiveSensitivity(N_BEAMS, target_rate=5e-3)
    background = BackgroundEstimator(N_BEAMS, N_BINS)
    model = MeasurementModel()
    acc = np.zeros((N_BEAMS, N_BINS))
    hits = total = 0
    delta = np.full(N_BEAMS, 7.0)
    started = False
    for i in range(1500):
        t = 0.1 * i
        z = mu + offset_db + 10 * np.log10(rng.gamma(shape, 1 / shape, (N_BEAMS, N_BINS)))
        if offset_db:
            bg = np.asarray(mu)
        else:
            if not background.ready:
                background.update(z, t)
                continue
            bg = background.background_db
        if i % 10 == 0 and adaptive.ready:
            if started:
                hits += int((acc > 0).sum())
                total += acc.size
            acc[:] = 0.0
            started = True
            delta = adaptive.sensitivity_db if fixed_db is None else np.full(N_BEAMS, fixed_db)
        if started:
            acc += log_likelihood_ratio(z, bg, model, delta).llr
        adaptive.update(z, bg, t)
        if not offset_db:
            background.update(z, t)
    return hits / total, float(np.mean(delta))


@pytest.mark.parametrize(
    ("offset_db", "shape"), [(0.0, 1.0), (2.0, 1.0), (0.0, 0.5)], ids=["rayleigh", "noise", "spiky"]
)
def test_adaptive_sensitivity_holds_its_rate_on_background(offset_db: float, shape: float) -> None:
    rate, delta = _realised_rate(offset_db=offset_db, shape=shape)
    assert 0.6 * 5e-3 <= rate <= 1.5 * 5e-3, (rate, delta)
    if offset_db or shape != 1.0:
        fixed, _ = _realised_rate(offset_db=offset_db, shape=shape, fixed_db=7.0)
        assert fixed > 3 * 5e-3  # the paper's fixed 7 dB does not hold it
        assert delta > 8.0


def test_an_echo_does_not_raise_the_sensitivity() -> None:
    rng = np.random.default_rng(4)
    bg = np.full((N_BEAMS, N_BINS), 60.0)
    plain, echoed = AdaptiveSensitivity(N_BEAMS), AdaptiveSensitivity(N_BEAMS)
    for i in range(60):
        z = bg + 10 * np.log10(rng.standard_exponential((N_BEAMS, N_BINS)))
        plain.update(z, bg, 0.1 * i)
        z = z.copy()
        z[2, 100 - i % 40 : 103 - i % 40] += 25.0  # a strong target closing in, three bins
        echoed.update(z, bg, 0.1 * i)
    assert abs(echoed.sensitivity_db[2] - plain.sensitivity_db[2]) < 0.3


def test_warm_up_and_reset_give_the_default() -> None:
    est = AdaptiveSensitivity(2, default_db=5.0)
    np.testing.assert_array_equal(est.sensitivity_db, [5.0, 5.0])
    assert not est.ready
    z = np.random.default_rng(0).standard_exponential((2, 50))
    for i in range(12):
        est.update(10 * np.log10(z), np.zeros((2, 50)), 0.1 * i)
    assert est.ready
    est.reset()
    assert not est.ready


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"target_rate": 0.7}, "target_rate"),
        ({"target_rate": 0.0}, "target_rate"),
        ({"window_pings": 0}, "window_pings"),
        ({"time_constant_s": -1.0}, "time_constant_s"),
        ({"min_db": 5.0, "max_db": 4.0}, "min_db"),
        ({"family": "gauss"}, "family"),
        ({"min_samples": 1}, "min_samples"),
    ],
)
def test_bad_parameters_are_rejected(kwargs: dict[str, object], key: str) -> None:
    with pytest.raises(ConfigError, match=key):
        AdaptiveSensitivity(3, **kwargs)  # type: ignore[arg-type]


def test_mismatched_shapes_are_rejected() -> None:
    with pytest.raises(InputError, match="must both have shape"):
        AdaptiveSensitivity(3).update(np.zeros((3, 10)), np.zeros((3, 9)), 0.0)


def test_rate_and_window_are_checked_in_the_functions() -> None:
    with pytest.raises(ConfigError, match="target_rate"):
        sensitivity_for_rate(0.6)
    with pytest.raises(ConfigError, match="window_pings"):
        evidence_rate(7.0, 0)


def test_the_lognormal_family_is_calibrated_too() -> None:
    rng = np.random.default_rng(2)
    est = AdaptiveSensitivity(1, family="lognormal", target_rate=5e-3)
    bg = np.zeros((1, 2000))
    for i in range(40):
        est.update(rng.normal(-2.51, 5.57, (1, 2000)), bg, 0.1 * i)
    # The family's own model, level in dB ~ N(b, σ): Δ = 2 σ z_(1-a) / sqrt(10), z = 2.576.
    expected = 2 * (5.57 * 2.5758 / math.sqrt(10))
    assert float(est.sensitivity_db[0]) == pytest.approx(expected, abs=0.8)


# ------------------------------------------------------------------ the avoider setting
def test_avoider_settings_are_validated() -> None:
    with pytest.raises(ConfigError, match="adaptive_target_rate"):
        AvoiderConfig(adaptive_target_rate=0.7)
    with pytest.raises(ConfigError, match="adaptive_sensitivity"):
        AvoiderConfig(adaptive_sensitivity="yes")  # type: ignore[arg-type]


def test_the_avoider_uses_a_sensitivity_per_beam() -> None:
    g = SonarGeometry.paper_9beam()
    rng = np.random.default_rng(5)
    fixed = Avoider(g, AvoiderConfig())
    adaptive = Avoider(g, AvoiderConfig(adaptive_sensitivity=True))
    for n in range(60):
        level = 60 + 10 * np.log10(rng.standard_exponential((g.n_beams, g.n_bins)))
        level[0] += 3.0  # beam 0 raised by noise the background has not learnt
        nav = NavState(t_s=0.1 * n, speed_mps=1.5)
        fixed.step(Ping(0.1 * n, level), nav)
        adaptive.step(Ping(0.1 * n, level), nav)
    np.testing.assert_array_equal(fixed.sensitivity_db, np.full(g.n_beams, 7.0))
    assert adaptive.sensitivity_db.shape == (g.n_beams,)
    assert np.all(np.abs(adaptive.sensitivity_db[1:] - 6.9) < 1.5)
    adaptive.reset()
    np.testing.assert_array_equal(adaptive.sensitivity_db, np.full(g.n_beams, 7.0))
