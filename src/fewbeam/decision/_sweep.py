"""Cells of a polar grid swept by a vehicle moving along sampled trajectories.

The region swept by a trajectory is the set of points within ``rho`` (the vehicle's radius
plus a margin) of its path: a tube with spherical end caps (the Minkowski sum of the path
with a ball). A cell is swept if it intersects that region. The region is represented by
test points -- filled cross-section disks (concentric rings) perpendicular to the path at
every path sample, and filled balls at the start and end -- spaced no farther apart than
``step_m`` in every direction, located with :meth:`PolarGrid.locate`; the union of their
cells is the swept set. With ``step_m`` below half the bin length no cell crossed by the
tube is missed except slivers thinner than ``step_m``.

On a 2-D grid of the 2 x 2-D approximation the path is projected orthogonally onto the
grid's plane (the horizontal map is a map of the x-y plane, the vertical map of the x-z
plane), so the tube becomes a band of half-width ``rho`` in that plane.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import scipy.sparse as sp

from fewbeam.map import PolarGrid

__all__ = ["locate_body_points", "swept_cell_operator"]


def _disk_offsets(rho_m: float, step_m: float) -> npt.NDArray[np.float64]:
    """Points filling a disk of radius rho, in its own plane, shape ``(n, 2)``."""
    n_rings = max(1, math.ceil(rho_m / step_m))
    out = [np.zeros((1, 2))]
    for k in range(1, n_rings + 1):
        radius = rho_m * k / n_rings
        n = max(6, math.ceil(2.0 * math.pi * radius / step_m))
        ang = 2.0 * math.pi * (np.arange(n) + 0.5 * (k % 2)) / n
        out.append(radius * np.stack((np.cos(ang), np.sin(ang)), axis=-1))
    return np.concatenate(out)


def _ball_offsets(rho_m: float, step_m: float) -> npt.NDArray[np.float64]:
    """Points filling a ball of radius rho (Fibonacci spheres on nested shells), ``(n, 3)``."""
    n_shells = max(1, math.ceil(rho_m / step_m))
    out = [np.zeros((1, 3))]
    golden = math.pi * (3.0 - math.sqrt(5.0))
    for k in range(1, n_shells + 1):
        radius = rho_m * k / n_shells
        n = max(12, math.ceil(4.0 * math.pi * radius**2 / step_m**2 * 1.2))
        i = np.arange(n) + 0.5
        zc = 1.0 - 2.0 * i / n
        rc = np.sqrt(1.0 - zc**2)
        phi = golden * i
        out.append(radius * np.stack((rc * np.cos(phi), rc * np.sin(phi), zc), axis=-1))
    return np.concatenate(out)


def _tube_points(
    path_m: npt.NDArray[np.float64], rho_m: float, step_m: float
) -> npt.NDArray[np.float64]:
    """Test points filling the tube around each path, shape ``(n_paths, n_points, 3)``."""
    tangent = np.gradient(path_m, axis=1) if path_m.shape[1] > 1 else np.zeros_like(path_m)
    norm = np.linalg.norm(tangent, axis=-1, keepdims=True)
    fwd = np.array([1.0, 0.0, 0.0])
    tangent = np.where(norm > 1e-12, tangent / np.maximum(norm, 1e-300), fwd)
    ref = np.where(np.abs(tangent[..., 2:3]) < 0.9, [0.0, 0.0, 1.0], [0.0, 1.0, 0.0])
    n1 = np.cross(tangent, ref)
    n1 /= np.linalg.norm(n1, axis=-1, keepdims=True)
    n2 = np.cross(tangent, n1)
    disk = _disk_offsets(rho_m, step_m)  # (D, 2)
    basis = np.stack((n1, n2), axis=-2)  # (n, S, 2, 3)
    tube = (path_m[:, :, None, :] + disk @ basis).reshape(path_m.shape[0], -1, 3)
    ball = _ball_offsets(rho_m, step_m)  # (B, 3)
    caps = np.concatenate(
        (path_m[:, :1, None, :] + ball, path_m[:, -1:, None, :] + ball), axis=1
    ).reshape(path_m.shape[0], -1, 3)
    return np.concatenate((tube, caps), axis=1)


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
    step_m: float,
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
        Path samples in the body frame, shape ``(n_paths, n_samples, 3)`` (m), spaced by
        at most ``step_m``.
    rho_m
        Half-width of the swept tube: vehicle radius plus margin (m).
    step_m
        Spacing of the tube's test points (m).
    rows
        Paths to include, shape ``(n_paths,)``; the others get empty rows.
    excluded_cells
        Cells never counted, flat shape ``(grid.n_cells,)``.

    Returns
    -------
    scipy.sparse.csr_matrix
        Entry ``(t, c)`` is 1 when path ``t`` sweeps cell ``c`` (each cell once per path).

    Examples
    --------
    >>> from fewbeam.sonar import SonarGeometry
    >>> g = PolarGrid.from_geometry(SonarGeometry.paper_9beam())
    >>> path = np.zeros((1, 51, 3)); path[0, :, 0] = np.linspace(0.0, 5.0, 51)
    >>> A = swept_cell_operator(g, path, 0.3, 0.1)
    >>> sorted({int(c) // g.n_r for c in A.indices if c % g.n_r >= 5})  # beyond 1.1 m
    [6, 7, 8, 11, 12, 13, 16, 17, 18]
    """
    n_paths = paths_m.shape[0]
    use = np.ones(n_paths, dtype=bool) if rows is None else np.asarray(rows, dtype=bool)
    keys: list[npt.NDArray[np.int64]] = []
    chunk = max(1, 200_000 // max(1, paths_m.shape[1] * 40))
    for start in range(0, n_paths, chunk):
        idx = np.arange(start, min(start + chunk, n_paths))
        idx = idx[use[idx]]
        if idx.size == 0:
            continue
        pts = _tube_points(paths_m[idx], rho_m, step_m)
        cells = locate_body_points(grid, pts)  # (n, P)
        row = np.broadcast_to(idx[:, None], cells.shape)
        ok = cells >= 0
        if excluded_cells is not None:
            ok &= ~excluded_cells[np.maximum(cells, 0)]
        keys.append(np.unique(row[ok] * np.int64(grid.n_cells) + cells[ok]))
    flat = np.concatenate(keys) if keys else np.zeros(0, dtype=np.int64)
    r, c = np.divmod(flat, np.int64(grid.n_cells))
    data = np.ones(flat.size)
    return sp.csr_matrix((data, (r, c)), shape=(n_paths, grid.n_cells))
