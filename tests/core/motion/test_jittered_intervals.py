"""A live ping clock jitters: the motion operators it needs must recur (docs/live.md).

Two rules keep them cached: the avoider rounds the interval it propagates over to
``AvoiderConfig.interval_quantum_s`` and carries the rest to the next ping, and a component
navigation did not give (``Marginal.unknown``) puts its nodes on the nearest lattice point
instead of the corners of their cells.
"""

from __future__ import annotations

import numpy as np

from fewbeam import Avoider, AvoiderConfig, NavState, Ping, SonarGeometry
from fewbeam.map import PolarMap
from fewbeam.motion import MotionConfig, Propagator, motion_distribution_from_nav


def _propagator() -> Propagator:
    grid = PolarMap(SonarGeometry.paper_9beam(), "2x2d").grids[0].grid
    return Propagator(grid, MotionConfig())


def test_unknown_motion_needs_one_operator_per_node() -> None:
    prop = _propagator()
    unknown = motion_distribution_from_nav(None)
    assert unknown.surge.unknown
    assert unknown.sway.unknown
    assert unknown.heave.unknown
    for tau in (0.0975, 0.1, 0.1025, 0.5):
        keys = prop._merged_keys(unknown, tau)
        assert len(keys) == 27  # 3 x 3 x 3 nodes, each on its nearest lattice point
        assert abs(sum(keys.values()) - 1.0) < 1e-12
    # The nodes move by a few mm between jittered intervals: most operators are shared.
    a, b = prop._merged_keys(unknown, 0.1), prop._merged_keys(unknown, 0.1025)
    assert len(set(a) & set(b)) >= 9


def test_navigated_motion_is_still_interpolated() -> None:
    prop = _propagator()
    nav = NavState(t_s=0.0, speed_mps=1.5, speed_std_mps=0.3, sway_mps=0.0, heave_mps=0.0,
                   sway_std_mps=0.0, heave_std_mps=0.0)  # fmt: skip
    d = motion_distribution_from_nav(nav)
    assert not d.surge.unknown
    keys = prop._merged_keys(d, 0.1)
    # 3 surge nodes, the outer two split between the 2 lattice points around them (the
    # middle one, 15 cm, is on one).
    assert len(keys) == 5
    mean = sum(k[0] * w for k, w in keys.items()) * MotionConfig().displacement_step_m
    assert abs(mean - 0.15) < 1e-9  # the interpolation keeps the mean displacement exact


def test_interval_rounding_carries_the_rest_to_the_next_ping() -> None:
    g = SonarGeometry.paper_9beam()
    cfg = AvoiderConfig()
    quantum = cfg.interval_quantum_s
    assert quantum == MotionConfig().displacement_step_m / cfg.max_speed_mps
    av = Avoider(g, cfg)
    rng = np.random.default_rng(5)
    levels = 60.0 + 10.0 * np.log10(rng.standard_exponential((g.n_beams, g.n_bins)))
    t = 0.0
    for _ in range(40):
        t += 0.1 + 0.002 * rng.standard_normal()
        av.step(Ping(t, levels), NavState(t_s=t, speed_mps=1.5))
        # Never more than half a quantum between the map's time and the pings'.
        assert abs(av._history.tau_residual) <= quantum / 2 + 1e-12
