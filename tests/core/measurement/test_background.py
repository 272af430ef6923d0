"""BackgroundEstimator: convergence, robustness to echoes, adaptation, state, errors."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest

from fewbeam.errors import ConfigError, InputError
from fewbeam.measurement import BackgroundEstimator, draw_levels
from fewbeam.measurement._background import _clipped_mean, _order_statistic_mean

FloatArray = npt.NDArray[np.float64]
NB, NBIN, DT = 9, 219, 0.1


def true_background() -> FloatArray:
    """Reverberation falling with range onto a noise floor (dB), beam by bin."""
    r = np.arange(NBIN)
    return np.broadcast_to(60.0 + 20.0 * np.exp(-r / 40.0), (NB, NBIN)).copy()


def warmed(rng: np.random.Generator, n_pings: int = 200, **kwargs: float) -> BackgroundEstimator:
    est = BackgroundEstimator(NB, NBIN, **kwargs)  # type: ignore[arg-type]
    bg = true_background()
    for n in range(n_pings):
        est.update(draw_levels(bg, rng), DT * n)
    return est


def test_converges_to_stationary_background() -> None:
    rng = np.random.default_rng(11)
    est = warmed(rng, 300)
    err = est.background_db - true_background()
    assert est.ready
    assert abs(err.mean()) < 0.1  # unbiased for Rayleigh-faded background
    assert math.sqrt((err**2).mean()) < 0.4
    assert np.abs(err).max() < 1.5


def test_converges_with_missing_samples() -> None:
    rng = np.random.default_rng(12)
    est = BackgroundEstimator(NB, NBIN)
    bg = true_background()
    for n in range(300):
        z = draw_levels(bg, rng)
        z[rng.uniform(size=z.shape) < 0.2] = np.nan
        z[0, 5] = np.nan  # never observed
        est.update(z, DT * n)
    err = est.background_db - bg
    assert np.isnan(est.background_db[0, 5])
    assert est.state.counts[0, 5] == 0
    finite = np.isfinite(err)
    assert finite.sum() == err.size - 1
    assert abs(err[finite].mean()) < 0.15


def moving_echo_run(seed: int, **kwargs: float) -> tuple[FloatArray, FloatArray]:
    """Two estimators fed the same faded background, one with a 30 dB echo 2 bins long
    approaching one bin per ping; returns both estimates over the bins the echo crossed."""
    rng = np.random.default_rng(seed)
    bg = true_background()
    plain = BackgroundEstimator(NB, NBIN, **kwargs)  # type: ignore[arg-type]
    echo = BackgroundEstimator(NB, NBIN, **kwargs)  # type: ignore[arg-type]
    for n in range(200):
        z = draw_levels(bg, rng)
        plain.update(z, DT * n)
        echo.update(z, DT * n)
    for k in range(150):
        z = draw_levels(bg, rng)
        ze = z.copy()
        cells = slice(200 - k, 202 - k)
        target = draw_levels(bg[:, cells] + 30.0, rng)
        ze[:, cells] = 10 * np.log10(10 ** (z[:, cells] / 10) + 10 ** (target / 10))
        plain.update(z, 20.0 + DT * k)
        echo.update(ze, 20.0 + DT * k)
    crossed = slice(51, 202)
    return plain.background_db[:, crossed], echo.background_db[:, crossed]


def test_does_not_learn_a_moving_echo() -> None:
    plain, echo = moving_echo_run(21)
    learnt = echo - plain
    assert np.abs(learnt).max() < 1.0
    truth = true_background()[:, 51:202]
    assert np.abs((echo - truth).mean(axis=0)).max() < 1.0


def test_moving_echo_check_can_fail() -> None:
    # Without the median and the clip, the same run learns the echo: the test above bites.
    plain, echo = moving_echo_run(21, clip_db=60.0, smoothing_half_width_bins=0)
    assert np.abs(echo - plain).max() > 3.0


def test_stationary_narrow_echo_is_rejected_by_the_median() -> None:
    rng = np.random.default_rng(31)
    est = warmed(rng)
    bg = true_background()
    for k in range(100):  # 10 s = 2 time constants at the same bin
        mean = bg.copy()
        mean[:, 100] += 25.0
        est.update(draw_levels(mean, rng), 20.0 + DT * k)
    assert (est.background_db - bg)[:, 100].mean() < 3.0


def test_exclude_protects_a_wide_stationary_echo() -> None:
    rng = np.random.default_rng(32)
    a, b = warmed(rng), warmed(np.random.default_rng(32))
    bg = true_background()
    exclude = np.zeros((NB, NBIN), dtype=bool)
    exclude[:, 100:110] = True
    before = b.state
    for k in range(100):
        mean = bg.copy()
        mean[:, 100:110] += 25.0
        z = draw_levels(mean, rng)
        a.update(z, 20.0 + DT * k)
        b.update(z, 20.0 + DT * k, exclude=exclude)
    assert (a.background_db - bg)[:, 100:110].mean() > 10.0  # learnt without exclusion
    after = b.state
    np.testing.assert_array_equal(
        after.mean_intensity[:, 100:110], before.mean_intensity[:, 100:110]
    )
    np.testing.assert_array_equal(after.counts[:, 100:110], before.counts[:, 100:110])
    assert np.abs((b.background_db - bg)[:, 95:115]).mean() < 1.0


@pytest.mark.parametrize("step_db", [10.0, -10.0])
def test_adapts_to_a_step_within_a_few_time_constants(step_db: float) -> None:
    rng = np.random.default_rng(41)
    est = warmed(rng)
    bg = true_background() + step_db
    tau = est.time_constant_s
    n_steps = round(5 * tau / DT)
    for k in range(1, n_steps + 1):
        est.update(draw_levels(bg, rng), 20.0 + DT * k)
        if k == round(tau / DT):
            assert abs((est.background_db - bg).mean()) > 1.0  # not yet: it is robust
    assert abs((est.background_db - bg).mean()) < 0.5


def test_forgetting_follows_the_actual_time_step() -> None:
    # Once a cell has more than 1/alpha samples its gain is alpha = 1 - exp(-dt/tau).
    est = BackgroundEstimator(1, 1, time_constant_s=2.0, smoothing_half_width_bins=0, min_pings=1)
    for n in range(5):
        est.update([[60.0]], 0.1 * n)
    m0 = est.state.mean_intensity[0, 0]
    est.update([[61.0]], 0.4 + 0.5)  # 1 dB up (below the 6 dB clip), dt = 0.5 s
    alpha = 1 - math.exp(-0.5 / 2.0)
    assert alpha > 1 / 6
    kappa = _clipped_mean(1, 10**0.6)
    expected = m0 + alpha * (10**6.1 / kappa - m0)
    assert est.state.mean_intensity[0, 0] == pytest.approx(expected, rel=1e-12)
    est.update([[90.0]], 1.0)  # far above: clipped at 6 dB above the estimate
    m1 = expected
    alpha = 1 - math.exp(-0.1 / 2.0)
    gain = max(alpha, 1 / 7)
    expected = m1 + gain * (10**0.6 * m1 / kappa - m1)
    assert est.state.mean_intensity[0, 0] == pytest.approx(expected, rel=1e-12)


def test_warm_up_ready_and_reset() -> None:
    rng = np.random.default_rng(51)
    est = BackgroundEstimator(NB, NBIN, min_pings=5)
    assert not est.ready
    assert np.all(np.isnan(est.background_db))
    bg = true_background()
    for n in range(5):
        assert not est.ready
        est.update(draw_levels(bg, rng), DT * n)
    assert est.ready
    # Already usable before ready: the few-ping average is within a few dB.
    assert abs((est.background_db - bg).mean()) < 1.0
    st = est.state
    assert st.n_pings == 5
    assert st.t_start_s == 0.0
    assert st.t_last_s == pytest.approx(0.4)
    est.reset()
    assert not est.ready
    assert est.state.n_pings == 0
    assert np.all(np.isnan(est.background_db))


def test_a_long_gap_restarts_the_estimate() -> None:
    rng = np.random.default_rng(52)
    est = warmed(rng, 50)
    bg = true_background() + 15.0
    est.update(draw_levels(bg, rng), 50 * DT + est.max_gap_s + 1.0)
    st = est.state
    assert st.n_pings == 1
    assert not est.ready
    assert np.all(st.counts == 1)
    assert abs((est.background_db - bg).mean()) < 1.5  # from the new ping alone


def test_state_is_a_copy() -> None:
    est = warmed(np.random.default_rng(53), 3)
    st = est.state
    st.mean_intensity[:] = 0.0
    assert np.all(est.state.mean_intensity > 0)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_order_statistic_tables_match_monte_carlo(n: int) -> None:
    rng = np.random.default_rng(60 + n)
    x = np.sort(rng.standard_exponential((200_000, n)), axis=1)[:, (n + 1) // 2 - 1]
    se = x.std() / math.sqrt(x.size)
    assert abs(x.mean() - _order_statistic_mean(n, (n + 1) // 2)) < 5 * se
    y = np.minimum(x / _order_statistic_mean(n, (n + 1) // 2), 10**0.6)
    assert abs(y.mean() - _clipped_mean(n, 10**0.6)) < 5 * y.std() / math.sqrt(y.size)


@pytest.mark.parametrize(
    ("kwargs", "key", "match"),
    [
        ({"n_beams": 0}, "n_beams", "must be an integer >= 1"),
        ({"n_bins": 2.5}, "n_bins", "must be an integer >= 1"),
        ({"min_pings": 0}, "min_pings", "must be an integer >= 1"),
        ({"smoothing_half_width_bins": -1}, "smoothing_half_width_bins", "must be an integer >= 0"),
        ({"time_constant_s": 0.0}, "time_constant_s", "must be a finite number > 0"),
        ({"clip_db": math.inf}, "clip_db", "must be a finite number > 0"),
        ({"max_gap_s": -1.0}, "max_gap_s", "must be a finite number > 0"),
        ({"min_level_db": math.nan}, "min_level_db", "must be a finite number"),
        ({"min_level_db": 5.0, "max_level_db": 0.0}, "min_level_db", "must be below"),
    ],
)
def test_config_errors(kwargs: dict[str, object], key: str, match: str) -> None:
    args: dict[str, object] = {"n_beams": 2, "n_bins": 3, **kwargs}
    with pytest.raises(ConfigError, match=f"^{key}: {match}"):
        BackgroundEstimator(**args)  # type: ignore[arg-type]


def test_update_errors() -> None:
    est = BackgroundEstimator(2, 3)
    z = np.full((2, 3), 60.0)
    with pytest.raises(
        InputError, match=r"level_db must have shape \(n_beams, n_bins\) = \(2, 3\)"
    ):
        est.update(np.zeros((3, 2)), 0.0)
    with pytest.raises(InputError, match="level_db must be a numeric array"):
        est.update([["a"] * 3] * 2, 0.0)
    with pytest.raises(InputError, match="level_db must be real"):
        est.update(z + 1j, 0.0)
    with pytest.raises(InputError, match="t_s must be a finite real number"):
        est.update(z, math.nan)
    with pytest.raises(InputError, match=r"exclude must be a boolean array of shape \(2, 3\)"):
        est.update(z, 0.0, exclude=np.zeros((2, 3)))
    est.update(z, 1.0)
    with pytest.raises(
        InputError, match=r"t_s must increase from ping to ping: got 1\.0 after 1\.0"
    ):
        est.update(z, 1.0)
    assert est.state.n_pings == 1  # a rejected ping changes nothing


@pytest.mark.parametrize("h", [0, 1, 2, 3])
@pytest.mark.parametrize("n_bins", [1, 4, 23])
@pytest.mark.parametrize("nan_fraction", [0.0, 0.3])
def test_running_median_matches_loop(h: int, n_bins: int, nan_fraction: float) -> None:
    rng = np.random.default_rng(h * 100 + n_bins)
    est = BackgroundEstimator(3, n_bins, smoothing_half_width_bins=h)
    z = rng.uniform(40.0, 80.0, (3, n_bins))
    z[rng.uniform(size=z.shape) < nan_fraction] = np.nan
    usable = np.isfinite(z)
    got, n_used = est._smoothed_intensity(z, usable)
    for b in range(3):
        for i in range(n_bins):
            window = z[b, max(0, i - h) : i + h + 1]
            window = np.sort(window[np.isfinite(window)])
            assert n_used[b, i] == window.size
            if window.size == 0:
                assert np.isnan(got[b, i])
                continue
            k = (window.size + 1) // 2  # lower median, 1-based rank
            expected = 10 ** (window[k - 1] / 10) / _order_statistic_mean(window.size, k)
            assert got[b, i] == pytest.approx(expected, rel=1e-12)
