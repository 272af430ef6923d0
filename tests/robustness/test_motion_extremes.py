"""Propagation over displacements far beyond the map (bugs in ``fewbeam.motion``, issue 8).

The avoider no longer hands such distributions to the propagator (implausible navigation
falls back to the wide defaults), but ``Propagator.propagate`` is public. Any displacement
beyond the map's reach moves every cell out of the field of view: the result must be the
prior everywhere. ``Propagator._merged_keys`` casts ``d / displacement_step_m`` to int64
and packs three 21-bit keys into one integer: a displacement beyond 2**20 steps would wrap
around (a 2**22-step shift decoding as no shift at all), and one beyond the int64 range would
warn "invalid value encountered in cast"; the propagator clips each component to just beyond
the map's reach first. These tests were strict expected failures until that fix.
"""

from __future__ import annotations

import numpy as np

from fewbeam import SonarGeometry
from fewbeam.map import PolarGrid
from fewbeam.motion import Marginal, MotionConfig, MotionDistribution, Propagator

PRIOR = 1e-6
TAU_S = 0.1


def _propagate(surge_mps: float) -> np.ndarray:
    grid = PolarGrid.pair_from_geometry(SonarGeometry.cross(3, n_bins=40))[0]
    prop = Propagator(grid, MotionConfig())
    still = Marginal.fixed(0.0)
    dist = MotionDistribution(Marginal.fixed(surge_mps), still, still, still, still)
    return prop.propagate(np.full(grid.shape, 0.5), dist, TAU_S, PRIOR)


def test_a_shift_beyond_the_map_gives_the_prior() -> None:
    np.testing.assert_allclose(_propagate(6000.0), PRIOR)  # 600 m: fine


def test_a_shift_of_2_to_the_22_steps_gives_the_prior() -> None:
    surge = 2**22 * MotionConfig().displacement_step_m / TAU_S  # 21 km in one interval
    np.testing.assert_allclose(_propagate(surge), PRIOR)


def test_an_absurd_shift_gives_the_prior() -> None:
    np.testing.assert_allclose(_propagate(1e300), PRIOR)
