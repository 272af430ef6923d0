"""Swept cells: location with projections, and the tube against a dense independent sampler."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from _decision_helpers import paper_2x2, paper_3d, small_grids
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam.decision import (
    ACTIONS,
    TrajectoryEnsemble,
    TrajectoryModel,
    locate_body_points,
    swept_cell_operator,
)
from fewbeam.map import PolarGrid


def test_locate_3d_matches_grid_locate() -> None:
    (g,) = paper_3d()
    rng = np.random.default_rng(1)
    r = rng.uniform(0.1, 49.0, 200)
    az = rng.uniform(-0.7, 0.7, 200)
    el = rng.uniform(-0.7, 0.7, 200)
    pts = np.stack((r * np.cos(el) * np.cos(az), r * np.cos(el) * np.sin(az), -r * np.sin(el)), -1)
    np.testing.assert_array_equal(locate_body_points(g, pts), g.locate(r, az, el))


def test_locate_projects_onto_the_plane_of_a_2d_grid() -> None:
    h, v = paper_2x2()
    p = np.array([[10.0, 3.0, -4.0]])
    # horizontal map: x-y plane, so z is ignored
    q = p.copy()
    q[0, 2] = 0.0
    assert locate_body_points(h, p)[0] == locate_body_points(h, q)[0] >= 0
    assert locate_body_points(h, p)[0] == h.locate(np.hypot(10.0, 3.0), np.arctan2(3.0, 10.0), 0.0)
    # vertical map: x-z plane, so y is ignored; 4 m up at 10 m is elevation +21.8 deg (V+1)
    q = p.copy()
    q[0, 1] = 0.0
    assert locate_body_points(v, p)[0] == locate_body_points(v, q)[0]
    assert int(locate_body_points(v, p)[0]) // v.n_r == 3
    assert locate_body_points(v, np.array([[-1.0, 0.0, 0.0]]))[0] == -1


def _dense_oracle(
    grid: PolarGrid, paths: npt.NDArray[np.float64], rho_m: float, spacing_m: float
) -> list[set[int]]:
    """Cells within rho of each path: a cubic lattice of spacing_m filling a ball at every
    path sample (samples closer than 0.1 m, so the balls fill the tube)."""
    ax = np.arange(-rho_m, rho_m + spacing_m / 2, spacing_m)
    cube = np.stack(np.meshgrid(ax, ax, ax, indexing="ij"), -1).reshape(-1, 3)
    ball = cube[np.linalg.norm(cube, axis=1) <= rho_m]
    out = []
    for full_path in paths:
        gaps = np.linalg.norm(np.diff(full_path, axis=0), axis=-1)
        stride = max(1, int(0.1 // max(float(gaps.max()), 1e-9)))
        path = np.concatenate((full_path[::stride], full_path[-1:]))
        cells = locate_body_points(grid, path[:, None, :] + ball[None, :, :]).ravel()
        out.append({int(c) for c in np.unique(cells[cells >= 0])})
    return out


@settings(max_examples=5, deadline=None)
@given(seed=st.integers(0, 10_000), speed=st.floats(0.2, 0.5), kind=st.sampled_from([0, 1, 2]))
def test_swept_cells_between_dense_oracles(seed: int, speed: float, kind: int) -> None:
    """Fast swept set S(rho) lies between the dense oracle's sets at rho - d and rho + d.

    d = 5 cm covers the oracle's own lattice (2.5 cm); changing rho by 0.1 m in the fast
    code breaks the test.
    """
    g3, pair = small_grids(seed)
    grid = (g3[0], pair[0], pair[1])[kind]
    ens = TrajectoryEnsemble.sample(TrajectoryModel(), ACTIONS, 1, np.random.default_rng(seed))
    ts = ens.at_speed(speed, horizon_s=8.0, step_m=0.1)
    paths = ts.points_m.reshape(-1, *ts.points_m.shape[2:])
    rho, d = 0.3, 0.05
    fast = swept_cell_operator(grid, paths, rho)
    inner = _dense_oracle(grid, paths, rho - d, 0.025)
    outer = _dense_oracle(grid, paths, rho + d, 0.025)
    for t in range(paths.shape[0]):
        cells = {int(c) for c in fast.indices[fast.indptr[t] : fast.indptr[t + 1]]}
        assert inner[t] <= cells, f"path {t}: fast sweep misses cells"
        assert cells <= outer[t], f"path {t}: fast sweep has cells beyond rho"


def test_operator_rows_exclusions_and_entries() -> None:
    (g,) = paper_3d()
    ens = TrajectoryEnsemble.sample(TrajectoryModel(), ACTIONS, 3, np.random.default_rng(0))
    ts = ens.at_speed(1.5, horizon_s=10.0, step_m=0.1)
    paths = ts.points_m.reshape(-1, *ts.points_m.shape[2:])
    full = swept_cell_operator(g, paths, 0.45)
    assert full.shape == (15, g.n_cells)
    assert np.all(full.data == 1.0)
    for t in range(15):  # each cell at most once per trajectory
        row = full.indices[full.indptr[t] : full.indptr[t + 1]]
        assert row.size == np.unique(row).size > 50
    rows = np.zeros(15, dtype=bool)
    rows[[0, 4]] = True
    sub = swept_cell_operator(g, paths, 0.45, rows=rows)
    assert sub.getnnz(axis=1)[~rows].sum() == 0
    assert (sub[[0, 4]] != full[[0, 4]]).nnz == 0
    excl = np.zeros(g.n_cells, dtype=bool)
    excl[(2 * g.n_el + 2) * g.n_r : (2 * g.n_el + 3) * g.n_r] = True  # centre sector
    ex = swept_cell_operator(g, paths, 0.45, excluded_cells=excl)
    assert ex[:, excl].nnz == 0
    assert full[:, excl].nnz > 0
    assert (ex[:, ~excl] != full[:, ~excl]).nnz == 0


def test_straight_tube_in_3d_sweeps_centre_and_near_neighbours_only() -> None:
    (g,) = paper_3d()
    path = np.zeros((1, 201, 3))
    path[0, :, 0] = np.linspace(0.0, 20.0, 201)
    a = swept_cell_operator(g, path, 0.45)
    sector = a.indices // g.n_r
    rng_bin = a.indices % g.n_r
    centre = 2 * g.n_el + 2
    # beyond 0.45 / tan(5 deg) = 5.1 m the tube lies inside the centre sector
    assert set(sector[rng_bin * g.range_edges_m[1] > 5.2].tolist()) == {centre}
    # every range bin up to 20.45 m is swept in the centre sector, none beyond
    centre_bins = np.sort(rng_bin[sector == centre])
    last = int(np.searchsorted(g.range_edges_m, 20.45)) - 1
    np.testing.assert_array_equal(centre_bins, np.arange(last + 1))
