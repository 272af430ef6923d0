"""Cells of a polar grid swept by a vehicle moving along sampled trajectories.

The region swept by a trajectory is the set of points within ``rho`` (the vehicle's radius
plus a margin) of its path: a tube with spherical end caps (the Minkowski sum of the path
with a ball). A cell is swept if it comes within ``rho`` of the path.

The test is exact per path sample. For a ball of radius ``rho`` centred at a point ``p``
(range ``R``, direction ``d``) and a cell (ranges ``[r0, r1]``, angular sector ``Ω``), let
``γ`` be the angle from ``d`` to the nearest direction of ``Ω``. Every point ``r u`` of the
cell (``u ∈ Ω``) is at least as far from ``p`` as ``r u*`` with ``u*`` that nearest
direction, since ``|p - r u|² = R² + r² - 2 R r cos∠(d, u)``. So the cell meets the ball iff
``[r0, r1]`` meets the interval of ``r >= 0`` with ``|p - r u*| <= rho``::

    R cos γ - sqrt(rho² - R² sin² γ)  <=  r  <=  R cos γ + sqrt(rho² - R² sin² γ)

(empty if ``R sin γ > rho``). ``γ`` is exact for the az-el rectangles of the grid: along the
meridian when ``d``'s azimuth lies in the sector, otherwise the distance to the nearer
boundary meridian arc (the perpendicular foot, or an arc end). The path is sampled at a
spacing ``s`` (subdivided to at most ``rho / 2`` if coarser) and the balls get radius
``sqrt(rho² + (s/2)²)``, so that their union contains the tube of radius ``rho`` (and lies
within ``s² / (8 rho)`` of it): no cell the tube touches is missed.

On a 2-D grid of the 2 x 2-D approximation the path is projected orthogonally onto the
grid's plane (the horizontal map is a map of the x-y plane, the vertical map of the x-z
plane), so the tube becomes a band of half-width ``rho`` in that plane and ``γ`` is the
plane angle to the sector.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import scipy.sparse as sp

from fewbeam.map import PolarGrid

__all__ = ["locate_body_points", "swept_cell_operator"]


def _angle_to_interval(
    a: npt.NDArray[np.float64], lo: npt.NDArray[np.float64], hi: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """Plane angle from ``a`` to the interval ``[lo, hi]`` (all within (-pi, pi])."""
    g = np.abs(a - np.clip(a, lo, hi))
    return np.minimum(g, 2.0 * np.pi - g)


def _angle_to_sectors_3d(
    p: npt.NDArray[np.float64], az: npt.NDArray[np.float64], el: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """Angle from each point's direction to each az-el sector, shape ``(n, n_az, n_el)``."""
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    rh = np.hypot(x, y)
    az_d = np.arctan2(y, x)[:, None, None]
    el_d = np.arctan2(-z, rh)[:, None, None]
    ce, se = np.cos(el_d), np.sin(el_d)
    a0, a1 = az[None, :-1, None], az[None, 1:, None]
    e0, e1 = el[None, None, :-1], el[None, None, 1:]
    # azimuth inside the sector: along the meridian to the elevation interval
    inside = (az_d >= a0) & (az_d <= a1)
    g_in = np.maximum(np.maximum(e0 - el_d, el_d - e1), 0.0)
    # otherwise: the nearer boundary meridian arc (perpendicular foot or an end)
    g_out = np.full(np.broadcast_shapes(az_d.shape, a0.shape, e0.shape), np.inf)
    for ab in (a0, a1):
        dz = az_d - ab
        h = ce * np.cos(dz)  # component along the meridian's horizontal direction
        e_foot = np.arctan2(se, h)
        on_arc = (h > 0.0) & (e_foot >= e0) & (e_foot <= e1)
        g_perp = np.arcsin(np.minimum(np.abs(ce * np.sin(dz)), 1.0))
        g_end = np.minimum(
            np.arccos(np.clip(h * np.cos(e0) + se * np.sin(e0), -1.0, 1.0)),
            np.arccos(np.clip(h * np.cos(e1) + se * np.sin(e1), -1.0, 1.0)),
        )
        g_out = np.minimum(g_out, np.where(on_arc, g_perp, g_end))
    return np.where(inside, g_in, g_out)


def _densify(path_m: npt.NDArray[np.float64], max_gap_m: float) -> npt.NDArray[np.float64]:
    """Subdivide every segment of the paths ``(n, S, 3)`` so no gap exceeds ``max_gap_m``."""
    if path_m.shape[1] < 2:
        return path_m
    gap = float(np.linalg.norm(np.diff(path_m, axis=1), axis=-1).max())
    m = math.ceil(gap / max_gap_m) if gap > max_gap_m else 1
    if m == 1:
        return path_m
    f = (np.arange(m) / m)[None, None, :, None]
    seg = path_m[:, :-1, None, :] + f * np.diff(path_m, axis=1)[:, :, None, :]
    return np.concatenate((seg.reshape(path_m.shape[0], -1, 3), path_m[:, -1:, :]), axis=1)


def locate_body_points(grid: PolarGrid, points_m: npt.ArrayLike) -> npt.NDArray[np.int64]:
    """Flat cell index of body-frame points on a grid, ``-1`` outside it.

    On a ``"3d"`` grid a point is located by its range, azimuth and elevation. On a
    ``"horizontal"`` grid it is first projected onto the x-y plane (range ``hypot(x, y)``,
    the grid's centre elevation); on a ``"vertical"`` grid onto the x-z plane (range
    ``hypot(x, z)``, the grid's centre azimuth).

    Parameters
    ----------
    grid
        The polar grid.
    points_m
        Points ``(..., 3)`` in the body frame (x fwd, y stbd, z down) (m).

    Returns
    -------
    numpy.ndarray
        Flat C-order indices over ``grid.shape``, shape ``points_m.shape[:-1]``.

    Examples
    --------
    >>> from fewbeam.sonar import SonarGeometry
    >>> h, v = PolarGrid.pair_from_geometry(SonarGeometry.paper_9beam())
    >>> pts = np.array([[10.0, 0.0, -1.5]])   # ahead, 8.5 deg up
    >>> int(locate_body_points(h, pts)[0]) == int(h.locate(10.0, 0.0, 0.0))
    True
    >>> int(locate_body_points(v, pts)[0]) // v.n_r   # vertical sector V+1
    3
    """
    p = np.asarray(points_m, dtype=np.float64)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    if grid.kind == "horizontal":
        el_c = 0.5 * (grid.elevation_edges_rad[0] + grid.elevation_edges_rad[-1])
        return grid.locate(np.hypot(x, y), np.arctan2(y, x), el_c)
    if grid.kind == "vertical":
        az_c = 0.5 * (grid.azimuth_edges_rad[0] + grid.azimuth_edges_rad[-1])
        return grid.locate(np.hypot(x, z), az_c, np.arctan2(-z, x))
    return grid.locate(
        np.sqrt(x * x + y * y + z * z), np.arctan2(y, x), np.arctan2(-z, np.hypot(x, y))
    )


def swept_cell_operator(
    grid: PolarGrid,
    paths_m: npt.NDArray[np.float64],
    rho_m: float,
    *,
    rows: npt.NDArray[np.bool_] | None = None,
    excluded_cells: npt.NDArray[np.bool_] | None = None,
) -> sp.csr_matrix:
    """Sparse indicator of the cells each path sweeps, shape ``(n_paths, grid.n_cells)``.

    Parameters
    ----------
    grid
        The polar grid.
    paths_m
        Path samples in the body frame, shape ``(n_paths, n_samples, 3)`` (m).
    rho_m
        Half-width of the swept tube: vehicle radius plus margin (m), > 0.
    rows
        Paths to include, shape ``(n_paths,)``; the others get empty rows.
    excluded_cells
        Cells never counted, flat shape ``(grid.n_cells,)``.

    Returns
    -------
    scipy.sparse.csr_matrix
        Entry ``(t, c)`` is 1 when path ``t`` comes within ``rho_m`` of cell ``c`` (each
        cell once per path).

    Examples
    --------
    >>> from fewbeam.sonar import SonarGeometry
    >>> g = PolarGrid.from_geometry(SonarGeometry.paper_9beam())
    >>> path = np.zeros((1, 51, 3)); path[0, :, 0] = np.linspace(0.0, 5.0, 51)
    >>> A = swept_cell_operator(g, path, 0.3)
    >>> sorted({int(c) // g.n_r for c in A.indices if c % g.n_r >= 5})  # beyond 1.1 m
    [6, 7, 8, 11, 12, 13, 16, 17, 18]
    """
    n_paths = paths_m.shape[0]
    use = np.ones(n_paths, dtype=bool) if rows is None else np.asarray(rows, dtype=bool)
    idx = np.flatnonzero(use)
    if idx.size == 0 or paths_m.shape[1] == 0:
        return sp.csr_matrix((n_paths, grid.n_cells))
    paths = _densify(np.asarray(paths_m[idx], dtype=np.float64), 0.5 * rho_m)
    if paths.shape[1] > 1:
        gap = np.linalg.norm(np.diff(paths, axis=1), axis=-1).max(axis=1)  # per path
    else:
        gap = np.zeros(paths.shape[0])
    rho = np.repeat(np.sqrt(rho_m**2 + (0.5 * gap) ** 2), paths.shape[1])[:, None]
    pts = paths.reshape(-1, 3)
    owner = np.repeat(idx, paths.shape[1])
    x, y, z = pts[:, 0], pts[:, 1], pts[:, 2]
    az, el = grid.azimuth_edges_rad, grid.elevation_edges_rad
    if grid.kind == "horizontal":
        big_r = np.hypot(x, y)
        gamma = _angle_to_interval(np.arctan2(y, x)[:, None], az[None, :-1], az[None, 1:])
        gamma = gamma[:, :, None]  # (n, n_az, 1)
    elif grid.kind == "vertical":
        big_r = np.hypot(x, z)
        gamma = _angle_to_interval(np.arctan2(-z, x)[:, None], el[None, :-1], el[None, 1:])
        gamma = gamma[:, None, :]  # (n, 1, n_el)
    else:
        big_r = np.sqrt(x * x + y * y + z * z)
        gamma = _angle_to_sectors_3d(pts, az, el)
    gamma = gamma.reshape(pts.shape[0], -1)  # (n, n_sectors), sector = j * n_el + k
    rr = big_r[:, None]
    disc = rho * rho - (rr * np.sin(gamma)) ** 2  # rho: (n, 1), per path
    hit = disc >= 0.0
    p_i, s_i = np.nonzero(hit)
    centre = rr[p_i, 0] * np.cos(gamma[p_i, s_i])
    half = np.sqrt(disc[p_i, s_i])
    lo, hi = np.maximum(centre - half, 0.0), centre + half
    edges = grid.range_edges_m
    # bins (r_i, r_{i+1}] meeting [lo, hi]
    i_lo = np.searchsorted(edges, lo, side="right") - 1
    i_hi = np.searchsorted(edges, hi, side="left") - 1
    i_lo = np.clip(i_lo, 0, grid.n_r)
    i_hi = np.minimum(i_hi, grid.n_r - 1)
    keep = (hi >= 0.0) & (i_hi >= i_lo)
    p_i, s_i, i_lo, i_hi = p_i[keep], s_i[keep], i_lo[keep], i_hi[keep]
    count = i_hi - i_lo + 1
    start = np.repeat(i_lo - np.cumsum(count) + count, count)
    bins = np.arange(int(count.sum())) + start
    cells = np.repeat(s_i.astype(np.int64) * grid.n_r, count) + bins
    path_of = np.repeat(owner[p_i], count)
    if excluded_cells is not None:
        ok = ~np.asarray(excluded_cells, dtype=bool)[cells]
        cells, path_of = cells[ok], path_of[ok]
    flat = np.unique(path_of * np.int64(grid.n_cells) + cells)
    r, c = np.divmod(flat, np.int64(grid.n_cells))
    return sp.csr_matrix((np.ones(flat.size), (r, c)), shape=(n_paths, grid.n_cells))
