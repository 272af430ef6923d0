"""The translation cache interpolates between lattice operators: check it against the exact
operator at off-lattice displacements (docs/theory-map-motion.md, "Cache, lattice
interpolation and the collapse of small spreads")."""

from __future__ import annotations

import numpy as np
import pytest

from fewbeam import PolarGrid, SonarGeometry
from fewbeam.motion import (
    Marginal,
    MotionConfig,
    MotionDistribution,
    Propagator,
    translation_operator,
)

PRIOR = 1e-6
TAU_S = 0.1


def _fixed(d: np.ndarray) -> MotionDistribution:
    f = Marginal.fixed
    return MotionDistribution(f(d[0] / TAU_S), f(d[1] / TAU_S), f(d[2] / TAU_S), f(0.0), f(0.0))


@pytest.mark.parametrize(("step_m", "tolerance"), [(0.01, 2e-3), (0.02, 2e-2)])
def test_interpolated_translation_matches_the_exact_operator(
    step_m: float, tolerance: float
) -> None:
    grid = PolarGrid.from_geometry(SonarGeometry.cross(3, n_bins=60, max_range_m=15.0))
    prop = Propagator(grid, MotionConfig(displacement_step_m=step_m, collapse_spread_m=0.0))
    p = np.full(grid.shape, PRIOR)
    p[:, :, 30:] = 0.5  # a wall of evidence beyond 7.5 m: a step field
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(4):
        d = np.array([rng.uniform(0.05, 0.25), rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03)])
        exact_op = translation_operator(grid, d, MotionConfig().quadrature_points)
        exact = np.clip(PRIOR + exact_op.matrix @ (p.reshape(-1) - PRIOR), 0.0, 1.0)
        approx = prop.propagate_translation(p, _fixed(d), TAU_S, PRIOR).reshape(-1)
        worst = max(worst, float(np.abs(exact - approx).max()))
    assert worst < tolerance


def test_on_a_lattice_point_interpolation_is_the_lattice_operator() -> None:
    grid = PolarGrid.pair_from_geometry(SonarGeometry.paper_9beam().with_bins(60, 15.0))[0]
    prop = Propagator(grid, MotionConfig(collapse_spread_m=0.0))
    p = np.random.default_rng(1).uniform(0.0, 0.5, grid.shape)
    d = np.array([0.15, 0.0, 0.0])  # 15 lattice steps of 1 cm
    op = translation_operator(grid, d, MotionConfig().quadrature_points)
    exact = np.clip(PRIOR + op.matrix @ (p.reshape(-1) - PRIOR), 0.0, 1.0)
    np.testing.assert_allclose(
        prop.propagate_translation(p, _fixed(d), TAU_S, PRIOR).reshape(-1), exact, atol=1e-12
    )
