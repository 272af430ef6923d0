"""PolarGrid: shapes, volumes, location and the 2 x 2-D pair."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam import GeometryError, PolarGrid, SonarGeometry


def test_paper_grid_shapes() -> None:
    g = SonarGeometry.paper_9beam()
    full = PolarGrid.from_geometry(g)
    assert full.shape == (5, 5, 219)
    assert full.n_cells == 5475
    assert int(full.observed.sum()) == 9
    assert full.sector_beam[2, 2] == g.beam_index("C")
    assert full.sector_beam[0, 0] == -1
    h, v = PolarGrid.pair_from_geometry(g)
    assert (h.kind, v.kind) == ("horizontal", "vertical")
    assert h.sector_beam[:, 0].tolist() == [0, 1, 2, 3, 4]
    assert v.sector_beam[0, :].tolist() == [5, 6, 2, 7, 8]
    np.testing.assert_allclose(np.degrees(h.elevation_edges_rad), [-5, 5])
    np.testing.assert_allclose(np.degrees(v.azimuth_edges_rad), [-5, 5])


def test_volumes_sum_to_the_spherical_sector() -> None:
    grid = PolarGrid.from_geometry(SonarGeometry.paper_9beam())
    half = math.radians(45.0)
    # Volume of r <= R, |az| <= 45 deg, |el| <= 45 deg: R^3/3 * 2*half * 2*sin(half)
    expected = 50.0**3 / 3.0 * (2 * half) * (2 * math.sin(half))
    assert grid.cell_volume_m3.sum() == pytest.approx(expected, rel=1e-12)


def test_volume_matches_a_monte_carlo_estimate() -> None:
    grid = PolarGrid.from_geometry(SonarGeometry.cross(3, n_bins=5, max_range_m=5.0))
    rng = np.random.default_rng(7)
    n = 400_000
    pts = rng.uniform(-5.0, 5.0, size=(n, 3))
    r = np.linalg.norm(pts, axis=1)
    az = np.arctan2(pts[:, 1], pts[:, 0])
    el = np.arcsin(np.clip(-pts[:, 2] / np.maximum(r, 1e-12), -1, 1))
    idx = grid.locate(r, az, el)
    counts = np.bincount(idx[idx >= 0], minlength=grid.n_cells).reshape(grid.shape)
    mc = counts * (10.0**3 / n)
    sel = grid.cell_volume_m3 > 2.0
    np.testing.assert_allclose(mc[sel], grid.cell_volume_m3[sel], rtol=0.1)


def test_locate_is_half_open_on_the_low_side() -> None:
    grid = PolarGrid.from_geometry(SonarGeometry.paper_9beam())
    edge = grid.range_edges_m[1]
    assert grid.locate(edge, 0.0, 0.0) == (2 * 5 + 2) * 219 + 0
    assert grid.locate(edge + 1e-9, 0.0, 0.0) == (2 * 5 + 2) * 219 + 1
    assert grid.locate(0.0, 0.0, 0.0) == -1
    assert grid.locate(60.0, 0.0, 0.0) == -1
    assert grid.locate(10.0, math.radians(50), 0.0) == -1
    # starboard is the high azimuth index, up the high elevation index
    j_k_i = np.unravel_index(int(grid.locate(10.0, math.radians(30), math.radians(30))), grid.shape)
    assert tuple(int(x) for x in j_k_i[:2]) == (4, 4)


@settings(max_examples=50, deadline=None)
@given(
    r=st.floats(0.01, 49.99),
    az=st.floats(-0.78, 0.78),
    el=st.floats(-0.78, 0.78),
)
def test_located_cell_contains_the_point(r: float, az: float, el: float) -> None:
    grid = PolarGrid.from_geometry(SonarGeometry.paper_9beam())
    flat = int(grid.locate(r, az, el))
    assert flat >= 0
    j, k, i = np.unravel_index(flat, grid.shape)
    assert grid.range_edges_m[i] < r <= grid.range_edges_m[i + 1]
    assert grid.azimuth_edges_rad[j] < az <= grid.azimuth_edges_rad[j + 1]
    assert grid.elevation_edges_rad[k] < el <= grid.elevation_edges_rad[k + 1]


def test_cell_centres_are_in_their_cells() -> None:
    grid = PolarGrid.from_geometry(SonarGeometry.cross(3, n_bins=4, max_range_m=4.0))
    c = grid.cell_centres_body().reshape(-1, 3)
    r = np.linalg.norm(c, axis=1)
    az = np.arctan2(c[:, 1], c[:, 0])
    el = np.arcsin(-c[:, 2] / r)
    np.testing.assert_array_equal(grid.locate(r, az, el), np.arange(grid.n_cells))


def test_grid_errors() -> None:
    edges = np.array([0.0, 1.0])
    with pytest.raises(GeometryError, match="range_edges_m must start at 0"):
        PolarGrid(edges + 1, edges, edges, np.zeros((1, 1)))
    with pytest.raises(GeometryError, match="azimuth_edges_rad must be a finite increasing"):
        PolarGrid(edges, edges[::-1], edges, np.zeros((1, 1)))
    with pytest.raises(GeometryError, match="sector_beam must have shape"):
        PolarGrid(edges, edges, edges, np.zeros((2, 1)))
    with pytest.raises(GeometryError, match="strictly within"):
        PolarGrid(edges, edges, np.array([0.0, 2.0]), np.zeros((1, 1)))
