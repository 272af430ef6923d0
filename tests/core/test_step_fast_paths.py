"""The avoider's unchecked per-ping paths give what the checked public parts give.

``Avoider.step`` calls its parts with ``check=False`` (its own state is valid by
construction) and screens a clean ping without per-sample masks. These tests rebuild the
pipeline from the public, checked calls and compare ping by ping, so that a fast path can
never drift from the documented behaviour.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fewbeam import Avoider, AvoiderConfig, NavState, Ping, SonarGeometry, Waypoint
from fewbeam.decision import DecisionMaker
from fewbeam.map import PolarMap
from fewbeam.measurement import BackgroundEstimator, MeasurementModel, log_likelihood_ratio
from fewbeam.measurement._likelihood import llr_values
from fewbeam.motion import MotionDistribution, Propagator, motion_distribution_from_nav

G = SonarGeometry.paper_9beam()
WAYPOINT = Waypoint(heading_rad=0.1, pitch_rad=0.0)


def _navs(n: int, seed: int) -> list[NavState]:
    rng = np.random.default_rng(seed)
    speed = 1.5 + np.cumsum(rng.normal(0.0, 0.005, n))
    sway = np.cumsum(rng.normal(0.0, 0.002, n))
    yaw = np.cumsum(rng.normal(0.0, 0.002, n))
    return [
        NavState(
            t_s=0.1 * i,
            speed_mps=float(speed[i]),
            speed_std_mps=0.05,
            sway_mps=float(sway[i]),
            sway_std_mps=0.05,
            heave_mps=0.0,
            heave_std_mps=0.05,
            yaw_rate_rps=float(yaw[i]),
            yaw_rate_std_rps=math.radians(0.5),
            pitch_rate_rps=0.0,
            pitch_rate_std_rps=math.radians(0.5),
            heading_rad=0.0,
            pitch_rad=0.0,
        )
        for i in range(n)
    ]


def _levels(n: int, seed: int, holes: bool) -> list[np.ndarray]:
    """Background pings with an echo closing in the centre beam; some with NaN holes."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        mean = np.full((G.n_beams, G.n_bins), 1e6)
        b = int((40.0 - 0.15 * i) / G.bin_length_m)
        if i >= 30 and 0 <= b < G.n_bins:
            mean[2, b] *= 100.0
        level = 10.0 * np.log10(mean * rng.standard_exponential(mean.shape))
        if holes and i % 7 == 3:
            level[rng.integers(0, G.n_beams), rng.integers(0, G.n_bins, 5)] = np.nan
        out.append(level)
    return out


class _Reference:
    """Propagate -> update -> choose from the public, checked calls."""

    def __init__(self, cfg: AvoiderConfig) -> None:
        self.cfg = cfg
        self.map = PolarMap(G, cfg.representation, cfg.prior, cfg.p_min, cfg.p_max)
        self.props = [Propagator(g.grid, cfg.motion) for g in self.map.grids]
        self.decider = DecisionMaker(
            tuple(g.grid for g in self.map.grids),
            cfg.decision,
            np.random.default_rng(cfg.decision.trajectory_seed),
        )
        self.bg = BackgroundEstimator(
            G.n_beams,
            G.n_bins,
            cfg.background_time_constant_s,
            min_pings=cfg.background_min_pings,
            min_level_db=cfg.measurement.min_level_db,
            max_level_db=cfg.measurement.max_level_db,
        )
        self.last_t: float | None = None

    def step(self, level: np.ndarray, nav: NavState) -> dict[str, float]:
        t = nav.t_s
        if self.last_t is not None:
            dist = motion_distribution_from_nav(nav, self.cfg.motion)
            for grid, prop in zip(self.map.grids, self.props, strict=True):
                p = prop.propagate(grid.probability(), dist, t - self.last_t, self.cfg.prior)
                grid.set_probability(p)
        self.last_t = t
        exclude = None
        if self.bg.ready:
            res = log_likelihood_ratio(level, self.bg.background_db, self.cfg.measurement)
            self.map.add_beam_log_likelihood_ratio(res.llr, res.valid)
            exclude = res.llr > 5.0
        self.bg.update(level, t, exclude=exclude)
        speed = min(max(float(nav.speed_mps or 0.0), 0.0), self.cfg.decision.max_speed_mps)
        result = self.decider.choose(
            tuple(g.probability() for g in self.map.grids), speed, (WAYPOINT.heading_rad, 0.0)
        )
        return dict(result.collision_probability)


@pytest.mark.parametrize("representation", ["2x2d", "3d"])
@pytest.mark.parametrize("holes", [False, True])
def test_step_matches_the_checked_parts(representation: str, holes: bool) -> None:
    cfg = AvoiderConfig(representation=representation)  # type: ignore[arg-type]
    av, ref = Avoider(G, cfg), _Reference(cfg)
    n = 220
    takeovers = 0
    for nav, level in zip(_navs(n, 3), _levels(n, 4, holes), strict=True):
        d = av.step(Ping(nav.t_s, level), nav, WAYPOINT)
        expected = ref.step(level, nav)
        takeovers += d.takeover
        for action, p in expected.items():
            assert d.collision_probability[action] == pytest.approx(p, rel=1e-9, abs=1e-15)
    assert takeovers > 0  # the echo was close enough to matter


def test_unchecked_propagate_equals_checked() -> None:
    pm = PolarMap(G)
    rng = np.random.default_rng(0)
    dist = MotionDistribution.normal([1.5, 0.05, 0.0, 0.02, 0.01], [0.05, 0.05, 0.05, 0.01, 0.01])
    for grid in pm.grids:
        prop = Propagator(grid.grid)
        p = rng.uniform(1e-7, 0.9, grid.grid.shape)
        a = prop.propagate(p, dist, 0.1, 1e-6)
        b = prop.propagate(p, dist, 0.1, 1e-6, check=False)
        np.testing.assert_array_equal(a, b)
        assert a.min() >= 0.0
        assert a.max() <= 1.0
        grid.set_probability(a)
        reference = grid.log_odds.copy()
        grid.set_probability(b, check=False)
        np.testing.assert_array_equal(grid.log_odds, reference)
        view = grid.probability(copy=False)
        assert not view.flags.writeable
        np.testing.assert_array_equal(view, grid.probability())


def test_unchecked_llr_and_map_update_equal_checked() -> None:
    rng = np.random.default_rng(1)
    model = MeasurementModel(sensitivity_db=7.0, saturation_db=95.0)
    z = 60.0 + 10.0 * np.log10(rng.standard_exponential((G.n_beams, G.n_bins))) * 3.0
    z[0, :5] = np.nan
    mu0 = np.full_like(z, 60.0)
    mu0[1, 10:20] = np.nan
    res = log_likelihood_ratio(z, mu0, model)
    np.testing.assert_array_equal(llr_values(z, mu0, model, 7.0, res.valid, res.saturated), res.llr)
    checked, unchecked = PolarMap(G), PolarMap(G)
    checked.add_beam_log_likelihood_ratio(res.llr, res.valid)
    unchecked.add_beam_log_likelihood_ratio(np.array(res.llr), check=False)
    for a, b in zip(checked.grids, unchecked.grids, strict=True):
        np.testing.assert_array_equal(a.log_odds, b.log_odds)


def test_unchecked_background_update_equals_checked() -> None:
    rng = np.random.default_rng(2)
    a, b = BackgroundEstimator(G.n_beams, G.n_bins), BackgroundEstimator(G.n_beams, G.n_bins)
    for i in range(40):
        z = 60.0 + 10.0 * np.log10(rng.standard_exponential((G.n_beams, G.n_bins)))
        if i % 5 == 2:
            z[3, 100:104] = np.nan
        exclude = np.zeros(z.shape, dtype=bool)
        exclude[i % G.n_beams, i] = True
        a.update(z, 0.1 * i, exclude=exclude)
        b.update(z, 0.1 * i, exclude=exclude, check=False)
        np.testing.assert_array_equal(a.background_db, b.background_db)
    view = b.background_db_view()
    assert not view.flags.writeable
    np.testing.assert_array_equal(view, a.background_db)
