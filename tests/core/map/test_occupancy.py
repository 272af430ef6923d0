"""OccupancyGrid and PolarMap: Bayes update against a loop, clamps, slices, errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import logit

from fewbeam import SonarGeometry
from fewbeam.errors import ConfigError, InputError
from fewbeam.map import OccupancyGrid, PolarGrid, PolarMap

GEOMETRY = SonarGeometry.paper_9beam().with_bins(12, 3.0)


def _loop_update(
    grid: PolarGrid, lo: np.ndarray, llr: np.ndarray, valid: np.ndarray, lmin: float, lmax: float
) -> np.ndarray:
    out = lo.copy()
    for j in range(grid.n_az):
        for k in range(grid.n_el):
            b = grid.sector_beam[j, k]
            if b < 0:
                continue
            for i in range(grid.n_r):
                if valid[b, i] and not np.isnan(llr[b, i]):
                    out[j, k, i] = min(lmax, max(lmin, out[j, k, i] + llr[b, i]))
    return out


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**16), kind=st.sampled_from(["3d", "h", "v"]))
def test_update_matches_a_per_cell_loop(seed: int, kind: str) -> None:
    rng = np.random.default_rng(seed)
    full = PolarGrid.from_geometry(GEOMETRY)
    h, v = PolarGrid.pair_from_geometry(GEOMETRY)
    grid = {"3d": full, "h": h, "v": v}[kind]
    occ = OccupancyGrid(grid, prior=1e-3, p_min=1e-5, p_max=0.99)
    start = rng.uniform(-8, 3, grid.shape)
    occ.set_log_odds(start)
    llr = rng.normal(0, 4, (GEOMETRY.n_beams, GEOMETRY.n_bins))
    llr[rng.uniform(size=llr.shape) < 0.1] = np.nan
    valid = rng.uniform(size=llr.shape) < 0.8
    expected = _loop_update(grid, occ.log_odds.copy(), llr, valid, *occ.log_odds_bounds)
    occ.add_beam_log_likelihood_ratio(llr, valid)
    np.testing.assert_allclose(occ.log_odds, expected, rtol=0, atol=1e-12)
    p = occ.probability()
    assert np.all((p >= occ.p_min * (1 - 1e-12)) & (p <= occ.p_max * (1 + 1e-12)))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**16))
def test_two_updates_commute_without_clamping(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a, b = (rng.normal(0, 1, (GEOMETRY.n_beams, GEOMETRY.n_bins)) for _ in range(2))
    m1, m2 = (PolarMap(GEOMETRY, "3d", prior=0.01, p_min=1e-9, p_max=1 - 1e-9) for _ in "ab")
    m1.add_beam_log_likelihood_ratio(a)
    m1.add_beam_log_likelihood_ratio(b)
    m2.add_beam_log_likelihood_ratio(b)
    m2.add_beam_log_likelihood_ratio(a)
    np.testing.assert_allclose(m1.probabilities()[0], m2.probabilities()[0], rtol=1e-12)


def test_clamps_keep_cells_changeable() -> None:
    occ = OccupancyGrid(PolarGrid.from_geometry(GEOMETRY))
    big = np.full((9, 12), 1e6)
    occ.add_beam_log_likelihood_ratio(big)
    c = occ.probability()[2, 2]
    np.testing.assert_allclose(c, 0.999)
    occ.add_beam_log_likelihood_ratio(-big)
    np.testing.assert_allclose(occ.probability()[2, 2], 1e-7, rtol=1e-9)
    # unobserved corner sectors never change through updates
    np.testing.assert_allclose(occ.probability()[0, 0], 1e-6, rtol=1e-9)
    occ.reset()
    np.testing.assert_allclose(occ.log_odds, logit(1e-6))


def test_centre_beam_feeds_both_planes_and_outer_beams_one() -> None:
    m = PolarMap(GEOMETRY)
    assert m.representation == "2x2d"
    llr = np.zeros((9, 12))
    llr[GEOMETRY.beam_index("C"), 4] = 5.0
    llr[GEOMETRY.beam_index("H+1"), 5] = 5.0
    llr[GEOMETRY.beam_index("V-2"), 6] = 5.0
    m.add_beam_log_likelihood_ratio(llr)
    hp, vp = m.probabilities()
    assert hp.shape == (5, 1, 12)
    assert vp.shape == (1, 5, 12)
    up = m.horizontal.prior_log_odds + 5.0
    np.testing.assert_allclose(m.horizontal.log_odds[2, 0, 4], up)
    np.testing.assert_allclose(m.vertical.log_odds[0, 2, 4], up)
    np.testing.assert_allclose(m.horizontal.log_odds[3, 0, 5], up)
    np.testing.assert_allclose(m.vertical.log_odds[0, 0, 6], up)
    assert int((m.horizontal.log_odds > m.horizontal.prior_log_odds).sum()) == 2
    assert int((m.vertical.log_odds > m.vertical.prior_log_odds).sum()) == 2
    np.testing.assert_allclose(m.horizontal.horizontal_slice()[:, 4], hp[:, 0, 4])
    np.testing.assert_allclose(m.vertical.vertical_slice()[:, 6], vp[0, :, 6])


def test_slices_copy_and_set_probability_of_the_3d_map() -> None:
    m = PolarMap(GEOMETRY, "3d", prior=1e-4)
    g = m.grids[0]
    p = np.random.default_rng(1).uniform(0, 1, g.grid.shape)
    g.set_probability(p)
    np.testing.assert_allclose(g.probability(), np.clip(p, 1e-7, 0.999), rtol=1e-9)
    assert g.horizontal_slice().shape == (5, 12)
    assert g.vertical_slice().shape == (5, 12)
    np.testing.assert_allclose(g.horizontal_slice(), g.probability()[:, 2, :])
    np.testing.assert_allclose(g.vertical_slice(), g.probability()[2, :, :])
    c = m.copy()
    c.reset()
    assert not np.allclose(m.probabilities()[0], c.probabilities()[0])
    assert c.grids[0].prior == 1e-4
    with pytest.raises(ValueError, match="read-only"):
        g.log_odds[0, 0, 0] = 1.0


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"prior": 0.0}, "strictly between 0 and 1"),
        ({"p_max": 1.0}, "strictly between 0 and 1"),
        ({"p_min": 1e-3}, "p_min <= prior <= p_max"),
        ({"prior": "small"}, "real number"),
    ],
)
def test_probability_parameter_errors(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        OccupancyGrid(PolarGrid.from_geometry(GEOMETRY), **kwargs)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=match):
        PolarMap(GEOMETRY, **kwargs)  # type: ignore[arg-type]


def test_input_errors() -> None:
    occ = OccupancyGrid(PolarGrid.from_geometry(GEOMETRY))
    with pytest.raises(InputError, match="must be a PolarGrid"):
        OccupancyGrid(GEOMETRY)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="must be a SonarGeometry"):
        PolarMap(occ)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="representation"):
        PolarMap(GEOMETRY, "4d")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="n_bins = 12"):
        occ.add_beam_log_likelihood_ratio(np.zeros((9, 11)))
    with pytest.raises(InputError, match="infinities"):
        occ.add_beam_log_likelihood_ratio(np.full((9, 12), np.inf))
    with pytest.raises(InputError, match="shape of llr"):
        occ.add_beam_log_likelihood_ratio(np.zeros((9, 12)), np.ones((9, 11), bool))
    with pytest.raises(InputError, match="boolean"):
        occ.add_beam_log_likelihood_ratio(np.zeros((9, 12)), np.ones((9, 12)))
    with pytest.raises(InputError, match="grid's shape"):
        occ.set_probability(np.zeros(3))
    with pytest.raises(InputError, match=r"within \[0, 1\]"):
        occ.set_probability(np.full(occ.grid.shape, 1.5))
    with pytest.raises(InputError, match="grid's shape"):
        occ.set_log_odds(np.zeros(3))
    with pytest.raises(InputError, match="NaN"):
        occ.set_log_odds(np.full(occ.grid.shape, np.nan))
    m3 = PolarMap(GEOMETRY, "3d")
    with pytest.raises(InputError, match="no separate horizontal"):
        _ = m3.horizontal
    with pytest.raises(InputError, match="no separate vertical"):
        _ = m3.vertical
    with pytest.raises(InputError, match=r"\(n_beams, n_bins\)"):
        m3.add_beam_log_likelihood_ratio(np.zeros((8, 12)))
