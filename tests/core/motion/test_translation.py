"""Translation operators against a Monte Carlo oracle of the overlap volumes."""

from __future__ import annotations

import numpy as np
import pytest

from fewbeam import SonarGeometry
from fewbeam.map import PolarGrid
from fewbeam.motion import translation_operator

N_MC = 40_000
#: Angular nodes of the operator under test: the midpoint rule's error on a cell whose
#: pre-image crosses a sector edge is below one node's share, 1/16 of an axis, and in
#: practice far less; the tolerance below allows 0.02 of the destination (see the test).
Q = (16, 16)


def _mc_fractions(
    grid: PolarGrid, src: tuple[int, int, int], d: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """V(c_i ∩ shift(c_m, -d)) / V(c_m) for every i, by uniform-by-volume points in c_m."""
    j, k, i = src
    r0, r1 = grid.range_edges_m[i], grid.range_edges_m[i + 1]
    a0, a1 = grid.azimuth_edges_rad[j], grid.azimuth_edges_rad[j + 1]
    s0, s1 = np.sin(grid.elevation_edges_rad[k]), np.sin(grid.elevation_edges_rad[k + 1])
    r = np.cbrt(rng.uniform(r0**3, r1**3, N_MC))
    a = rng.uniform(a0, a1, N_MC)
    s = rng.uniform(s0, s1, N_MC)
    c = np.sqrt(1 - s**2)
    x = r * c * np.cos(a) - d[0]  # the field moves by -d
    y = r * c * np.sin(a) - d[1]
    z = -r * s - d[2]
    rr = np.sqrt(x * x + y * y + z * z)
    dest = grid.locate(rr, np.arctan2(y, x), np.arctan2(-z, np.hypot(x, y)))
    return np.bincount(dest[dest >= 0], minlength=grid.n_cells) / N_MC


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_operator_matches_monte_carlo_overlaps(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n_per_fan = int(rng.choice([3, 5]))
    geometry = SonarGeometry.cross(n_per_fan, n_bins=6, max_range_m=6.0)
    grid = PolarGrid.from_geometry(geometry)
    d = rng.uniform(-0.4, 0.4, 3) + np.array([0.3, 0.0, 0.0])
    W = translation_operator(grid, d, Q).matrix.toarray()
    V = grid.cell_volume_m3.reshape(-1)
    for _ in range(4):
        src = (
            int(rng.integers(grid.n_az)),
            int(rng.integers(grid.n_el)),
            int(rng.integers(2, grid.n_r)),
        )
        m = np.ravel_multi_index(src, grid.shape)
        mc = _mc_fractions(grid, src, d, rng)
        op = W[:, m] * V / V[m]  # V(c_i ∩ shift(c_m)) / V(c_m) from the operator
        se = np.sqrt(mc * (1 - mc) / N_MC)
        tol = 5 * se + 0.02 * V / V[m] + 1e-9
        assert np.all(np.abs(op - mc) <= tol), (src, np.max(np.abs(op - mc) - tol))
        # the oracle can tell a wrong sign of motion apart
        wrong = translation_operator(grid, -d, Q).matrix.toarray()[:, m] * V / V[m]
        assert np.any(np.abs(wrong - mc) > tol)


def test_zero_displacement_is_the_identity_operator() -> None:
    grid = PolarGrid.from_geometry(SonarGeometry.paper_9beam().with_bins(20, 5.0))
    W = translation_operator(grid, [0.0, 0.0, 0.0]).matrix
    np.testing.assert_allclose(W.toarray(), np.eye(grid.n_cells), atol=1e-12)


def test_covered_fraction_is_a_fraction_and_the_far_ring_enters_from_outside() -> None:
    grid = PolarGrid.from_geometry(SonarGeometry.paper_9beam())
    op = translation_operator(grid, [0.15, 0.01, -0.01])
    assert np.all(op.covered <= 1 + 1e-12)
    assert np.all(op.covered >= 0)
    cov = op.covered.reshape(grid.shape)
    # moving forward by 0.15 m: about 0.15/0.228 of the last bin has no in-map source
    centre = cov[2, 2, -1]
    assert 1 - centre == pytest.approx(0.15 / grid.range_edges_m[1] * 1.0, rel=0.1)
    assert np.all(cov[:, :, 20:-1] > 0.9)


def test_pure_surge_far_from_the_sonar_is_a_range_shift() -> None:
    grid = PolarGrid.from_geometry(SonarGeometry.single_beam(n_bins=100, max_range_m=50.0))
    W = translation_operator(grid, [0.25, 0.0, 0.0]).matrix.toarray()
    # bin length 0.5 m: bin i receives half of bin i and half of bin i+1, in volume measure
    i = 80
    r = grid.range_edges_m
    expected_self = (r[i] + 0.25) ** 3 - r[i] ** 3
    expected_self /= r[i + 1] ** 3 - r[i] ** 3
    assert W[i, i] == pytest.approx(expected_self, abs=2e-3)
    assert W[i, i + 1] == pytest.approx(1 - expected_self, abs=2e-3)
