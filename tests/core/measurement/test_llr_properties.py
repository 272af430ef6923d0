"""Hypothesis properties of the log-likelihood ratio and the log-odds update."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from fewbeam.measurement import MeasurementModel, log_likelihood_ratio, posterior_log_odds

FloatArray = npt.NDArray[np.float64]

families = st.sampled_from(["exponential", "lognormal"])
saturations = st.one_of(st.none(), st.floats(60.0, 120.0))
any_levels = arrays(
    np.float64,
    st.tuples(st.integers(1, 4), st.integers(1, 16)),
    elements=st.one_of(
        st.floats(-1e4, 1e4),
        st.sampled_from([np.nan, np.inf, -np.inf]),
    ),
)


@settings(max_examples=60, deadline=None)
@given(
    z=any_levels,
    bg=st.floats(-200.0, 250.0),
    family=families,
    sat=saturations,
    lo=st.floats(-20.0, 20.0),
)
def test_zero_sensitivity_is_uninformative(
    z: FloatArray, bg: float, family: str, sat: float | None, lo: float
) -> None:
    model = MeasurementModel(sensitivity_db=0.0, family=family, saturation_db=sat)  # type: ignore[arg-type]
    res = log_likelihood_ratio(z, np.full(z.shape, bg), model)
    assert np.all(res.llr == 0.0)
    prior = np.full(z.shape, lo)
    np.testing.assert_array_equal(posterior_log_odds(prior, res.llr), prior)
    # A per-cell override of zero does the same with any model sensitivity.
    res2 = log_likelihood_ratio(z, np.full(z.shape, bg), MeasurementModel(), np.zeros(z.shape))
    assert np.all(res2.llr == 0.0)


@settings(max_examples=80, deadline=None)
@given(
    levels=st.lists(st.floats(-150.0, 300.0), min_size=2, max_size=40),
    bg=st.floats(0.0, 150.0),
    delta=st.floats(0.1, 20.0),
    family=families,
    sat=saturations,
)
def test_llr_increases_with_level(
    levels: list[float], bg: float, delta: float, family: str, sat: float | None
) -> None:
    z = np.sort(np.array(levels))[np.newaxis, :]
    model = MeasurementModel(sensitivity_db=delta, family=family, saturation_db=sat)  # type: ignore[arg-type]
    res = log_likelihood_ratio(z, np.full(z.shape, bg), model)
    llr = res.llr[0]
    assert np.all(np.diff(llr) >= -1e-12 * np.maximum(1.0, np.abs(llr[1:])))
    # Strictly increasing where neither sample is capped or censored and the levels differ
    # (and are not so far below the background that the change is below float resolution).
    free = (np.abs(llr) < model.max_abs_llr) & ~res.saturated[0] & (z[0] > bg - 40.0)
    for a in range(z.shape[1] - 1):
        if free[a] and free[a + 1] and z[0, a + 1] - z[0, a] > 0.01:
            assert llr[a + 1] > llr[a]
    assert np.all(np.abs(llr) <= model.max_abs_llr)


@settings(max_examples=60, deadline=None)
@given(
    z1=arrays(np.float64, (3, 7), elements=st.floats(30.0, 110.0)),
    z2=arrays(np.float64, (3, 7), elements=st.one_of(st.floats(30.0, 110.0), st.just(np.nan))),
    prior=arrays(np.float64, (3, 7), elements=st.floats(-15.0, 15.0)),
    family=families,
)
def test_two_pings_commute(z1: FloatArray, z2: FloatArray, prior: FloatArray, family: str) -> None:
    model = MeasurementModel(family=family, saturation_db=100.0)  # type: ignore[arg-type]
    bg = np.full((3, 7), 60.0)
    a = log_likelihood_ratio(z1, bg, model).llr
    b = log_likelihood_ratio(z2, bg, model).llr
    ab = posterior_log_odds(posterior_log_odds(prior, a), b)
    ba = posterior_log_odds(posterior_log_odds(prior, b), a)
    np.testing.assert_allclose(ab, ba, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ab, prior + a + b, rtol=1e-12, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(z=any_levels, family=families, sat=saturations)
def test_masks_partition_the_samples(z: FloatArray, family: str, sat: float | None) -> None:
    bg = np.full(z.shape, 60.0)
    bg.flat[0] = np.nan
    model = MeasurementModel(family=family, saturation_db=sat)  # type: ignore[arg-type]
    res = log_likelihood_ratio(z, bg, model)
    masks = np.stack([res.valid, res.missing, res.out_of_range, res.no_background])
    np.testing.assert_array_equal(masks.sum(axis=0), 1)
    assert not np.any(res.saturated & ~res.valid)
    assert np.all(res.llr[~res.valid] == 0.0)
    assert np.all(np.isfinite(res.llr))
    np.testing.assert_array_equal(res.missing, np.isnan(z))
