"""Propagator properties: bounds, identity, prior for entering cells, caching, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam import NavState, SonarGeometry
from fewbeam.errors import ConfigError, InputError
from fewbeam.map import PolarGrid
from fewbeam.motion import (
    Marginal,
    MotionConfig,
    MotionDistribution,
    Propagator,
    motion_distribution_from_nav,
)

PRIOR = 1e-6
GEOMETRY = SonarGeometry.paper_9beam().with_bins(30, 6.0)
GRIDS = {
    "3d": PolarGrid.from_geometry(GEOMETRY),
    "horizontal": PolarGrid.pair_from_geometry(GEOMETRY)[0],
    "vertical": PolarGrid.pair_from_geometry(GEOMETRY)[1],
}
PROPS = {
    (kind, rule): Propagator(grid, MotionConfig(combine=rule))  # type: ignore[arg-type]
    for kind, grid in GRIDS.items()
    for rule in ("sum", "union")
}

velocity = st.tuples(
    st.floats(-1.0, 3.0),
    st.floats(-0.5, 0.5),
    st.floats(-0.5, 0.5),
    st.floats(-0.5, 0.5),
    st.floats(-0.5, 0.5),
)
spread = st.tuples(*[st.floats(0.0, 0.2)] * 5)


@settings(max_examples=25, deadline=None)
@given(
    kind=st.sampled_from(list(GRIDS)),
    rule=st.sampled_from(["sum", "union"]),
    mean=velocity,
    std=spread,
    tau=st.floats(0.0, 0.3),
    seed=st.integers(0, 2**16),
)
def test_probabilities_stay_in_the_unit_interval(
    kind: str, rule: str, mean: tuple[float, ...], std: tuple[float, ...], tau: float, seed: int
) -> None:
    grid = GRIDS[kind]
    p = np.random.default_rng(seed).uniform(0, 1, grid.shape)
    p[..., 0] = 1.0
    out = PROPS[kind, rule].propagate(p, MotionDistribution.normal(mean, std), tau, PRIOR)
    assert out.shape == grid.shape
    assert np.all((out >= 0) & (out <= 1))


@settings(max_examples=20, deadline=None)
@given(
    kind=st.sampled_from(list(GRIDS)),
    rule=st.sampled_from(["sum", "union"]),
    mean=velocity,
    seed=st.integers(0, 2**16),
)
def test_zero_motion_or_zero_time_is_exactly_the_identity(
    kind: str, rule: str, mean: tuple[float, ...], seed: int
) -> None:
    grid = GRIDS[kind]
    p = np.random.default_rng(seed).uniform(0, 1, grid.shape)
    prop = PROPS[kind, rule]
    assert np.array_equal(prop.propagate(p, MotionDistribution.stationary(), 0.1, 0.3), p)
    assert np.array_equal(
        prop.propagate(p, MotionDistribution.normal(mean, [0.1] * 5), 0.0, 0.3), p
    )


@settings(max_examples=20, deadline=None)
@given(
    kind=st.sampled_from(list(GRIDS)),
    rule=st.sampled_from(["sum", "union"]),
    speed=st.floats(0.5, 2.5),
    prior=st.floats(1e-7, 0.2),
)
def test_cells_entering_the_field_of_view_take_the_prior_never_free(
    kind: str, rule: str, speed: float, prior: float
) -> None:
    grid = GRIDS[kind]
    prop = PROPS[kind, rule]
    empty = np.zeros(grid.shape)  # a map known to be free everywhere
    tau = 0.1
    dist = MotionDistribution.normal([speed, 0, 0, 0, 0], [0] * 5)
    out = prop.propagate(empty, dist, tau, prior)
    # the part of the far ring whose pre-image lies beyond the last edge R has no source:
    # along direction n that is rho > R - n·d (d = speed tau forward), in volume measure
    r_lo, r_hi = grid.range_edges_m[-2], grid.range_edges_m[-1]
    along = np.cos(grid.azimuth_centres_rad)[:, None] * np.cos(grid.elevation_centres_rad)
    cut = np.maximum(r_hi - speed * tau * along, r_lo)
    entering = (r_hi**3 - cut**3) / (r_hi**3 - r_lo**3)
    far = out[..., -1]
    assert np.all(far > 0.0)
    np.testing.assert_allclose(far, prior * entering, rtol=0.05)
    # and a map at the prior everywhere stays at the prior under the sum rule
    if rule == "sum":
        uniform = np.full(grid.shape, prior)
        np.testing.assert_allclose(prop.propagate(uniform, dist, tau, prior), prior, rtol=1e-9)


def test_union_never_exceeds_the_sum() -> None:
    grid = GRIDS["3d"]
    p = np.random.default_rng(5).uniform(0, 0.9, grid.shape)
    dist = MotionDistribution.normal([1.5, 0.1, 0.1, 0.2, 0.2], [0.3, 0.1, 0.1, 0.1, 0.1])
    s = PROPS["3d", "sum"].propagate(p, dist, 0.1, PRIOR)
    u = PROPS["3d", "union"].propagate(p, dist, 0.1, PRIOR)
    assert np.all(u <= s + 1e-12)
    assert np.any(u < s - 1e-4)


def test_the_averaged_operator_cache_gives_the_per_sample_result() -> None:
    grid = GRIDS["3d"]
    prop = Propagator(grid)
    p = np.random.default_rng(6).uniform(0, 0.5, grid.shape)
    dist = motion_distribution_from_nav(None)
    first = prop.propagate_translation(p, dist, 0.1, PRIOR)  # per-sample products
    second = prop.propagate_translation(p, dist, 0.1, PRIOR)  # builds the average
    third = prop.propagate_translation(p, dist, 0.1, PRIOR)  # uses it
    np.testing.assert_allclose(second, first, atol=1e-12)
    np.testing.assert_allclose(third, first, atol=1e-12)
    info = prop.cache_info()
    assert info["averaged_operators"] == 1
    assert info["averaged_hits"] == 1


def test_cache_is_bounded() -> None:
    prop = Propagator(GRIDS["horizontal"], MotionConfig(cache_size=3))
    p = np.full(GRIDS["horizontal"].shape, 0.1)
    for speed in np.linspace(0.5, 1.5, 8):
        prop.propagate(p, MotionDistribution.normal([speed, 0, 0, 0, 0], [0] * 5), 0.1, PRIOR)
    assert prop.cache_info()["translation_operators"] == 3


def test_quantisation_error_is_small_against_an_unquantised_operator() -> None:
    from fewbeam.motion import translation_operator

    grid = GRIDS["horizontal"]
    step = 0.005
    prop = Propagator(grid, MotionConfig(displacement_step_m=step))
    d = np.array([0.1524, 0.0013, 0.0])
    p = np.zeros(grid.shape)
    p[:, :, 12] = 1.0
    exact = translation_operator(grid, d).matrix @ p.reshape(-1)
    quant = prop.translation_operator(prop.lattice_key(d)).matrix @ p.reshape(-1)
    # moving a unit step by at most step/2 per axis changes the mass by ~ step/2 / bin
    bound = 1.5 * step / grid.range_edges_m[1]
    assert np.max(np.abs(exact - quant)) <= bound
    assert prop.lattice_key(d) == (30, 0, 0)


def test_marginals_and_distribution_sampling() -> None:
    m = Marginal.normal(2.0, 0.5, 3)
    assert m.mean == pytest.approx(2.0)
    assert float(m.weights @ (m.nodes - 2.0) ** 2) == pytest.approx(0.25)
    assert float(m.weights @ (m.nodes - 2.0) ** 4) == pytest.approx(3 * 0.5**4)
    u = Marginal.uniform(0.0, 2.5, 5)
    assert u.mean == pytest.approx(1.25)
    d = MotionDistribution.normal([1, 0, 0, 0, 0], [0.1, 0.1, 0, 0.1, 0.1])
    assert d.translation_mps.shape == (9, 3)
    assert d.rotation_rps.shape == (9, 2)
    assert d.translation_weights.sum() == pytest.approx(1.0)


def test_distribution_from_nav_uses_values_and_defaults() -> None:
    cfg = MotionConfig()
    nav = NavState(t_s=0.0, speed_mps=1.2, speed_std_mps=0.0, yaw_rate_rps=0.1)
    d = motion_distribution_from_nav(nav, cfg)
    assert d.surge.nodes.tolist() == [1.2]
    assert d.yaw_rate.mean == pytest.approx(0.1)
    assert float(d.yaw_rate.weights @ (d.yaw_rate.nodes - 0.1) ** 2) == pytest.approx(
        cfg.nav_rate_std_rps**2
    )
    assert d.sway.nodes.size == 3
    assert d.sway.mean == pytest.approx(0.0)
    wide = motion_distribution_from_nav(None, cfg)
    assert wide.surge.nodes.min() > 0
    assert wide.surge.nodes.max() < 2.5
    assert float(wide.pitch_rate.weights @ wide.pitch_rate.nodes**2) == pytest.approx(
        math.radians(10) ** 2
    )


# ------------------------------------------------------------------ errors
def test_propagate_errors() -> None:
    prop = PROPS["horizontal", "sum"]
    grid = GRIDS["horizontal"]
    p = np.full(grid.shape, 0.1)
    dist = MotionDistribution.stationary()
    with pytest.raises(InputError, match="grid's shape"):
        prop.propagate(np.zeros((2, 2)), dist, 0.1, PRIOR)
    with pytest.raises(InputError, match=r"within \[0, 1\]"):
        prop.propagate(p + 2.0, dist, 0.1, PRIOR)
    with pytest.raises(InputError, match=r"within \[0, 1\]"):
        prop.propagate(np.full(grid.shape, np.nan), dist, 0.1, PRIOR)
    with pytest.raises(InputError, match="MotionDistribution"):
        prop.propagate(p, "fast", 0.1, PRIOR)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="tau_s"):
        prop.propagate(p, dist, -0.1, PRIOR)
    with pytest.raises(InputError, match="prior"):
        prop.propagate(p, dist, 0.1, 1.5)
    with pytest.raises(InputError, match="PolarGrid"):
        Propagator("grid")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="MotionConfig"):
        Propagator(grid, {"combine": "sum"})  # type: ignore[arg-type]


def test_distribution_errors() -> None:
    with pytest.raises(InputError, match="std must be >= 0"):
        Marginal.normal(0.0, -1.0)
    with pytest.raises(InputError, match="low <= high"):
        Marginal.uniform(1.0, 0.0)
    with pytest.raises(InputError, match="n_points"):
        Marginal.normal(0.0, 1.0, 0)
    with pytest.raises(InputError, match="sum to 1"):
        Marginal(np.array([0.0, 1.0]), np.array([0.5, 0.6]))
    with pytest.raises(InputError, match="one length"):
        Marginal(np.array([0.0, 1.0]), np.array([1.0]))
    with pytest.raises(InputError, match="finite"):
        Marginal(np.array([np.inf]), np.array([1.0]))
    with pytest.raises(InputError, match="finite"):
        Marginal.fixed(math.nan)
    with pytest.raises(InputError, match="real number"):
        Marginal.fixed("1")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="5 values"):
        MotionDistribution.normal([1.0], [0.0])
    with pytest.raises(InputError, match="must be a Marginal"):
        MotionDistribution(1, 2, 3, 4, 5)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="NavState or None"):
        motion_distribution_from_nav({"speed": 1})  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"displacement_step_m": 0.0}, "displacement_step_m"),
        ({"quadrature_points": (4,)}, "quadrature_points"),
        ({"quadrature_points": (0, 4)}, "quadrature_points"),
        ({"combine": "max"}, "combine"),
        ({"cache_size": 0}, "cache_size"),
        ({"n_points": 0}, "n_points"),
        ({"unknown_speed_low_mps": math.inf}, "unknown_speed_low_mps"),
        ({"unknown_speed_low_mps": 3.0}, "unknown_speed_low_mps"),
        ({"unknown_rate_std_rps": -1.0}, "unknown_rate_std_rps"),
        ({"nav_speed_std_mps": "x"}, "nav_speed_std_mps"),
    ],
)
def test_config_errors(kwargs: dict[str, object], key: str) -> None:
    with pytest.raises(ConfigError, match=key):
        MotionConfig(**kwargs)  # type: ignore[arg-type]
