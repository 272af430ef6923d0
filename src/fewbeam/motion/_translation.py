"""Translation operators: overlap fractions of polar cells under a body-frame displacement.

When the vehicle moves by ``d = v tau`` in its body frame, the obstacle field moves by
``-d``: the content now at a point ``x`` was at ``x + d``. For destination cell ``c_i`` and
source cell ``c_m`` the weight of the paper's equation [Motion Model]::

    w_im = V(c_i ∩ shift(c_m, -d)) / V(c_i)
         = (1 / V(c_i)) ∫_{c_i} 1[x + d ∈ c_m] dV(x)

is integrated over the destination cell, in the volume element ``r² cos(el) dr daz del``
(``r² sin φ`` with the polar angle φ of the paper):

* in angle by equal-weight midpoint nodes in azimuth and in ``sin(el)`` (equal volume);
* along each node's ray ``x = ρ n`` exactly: the pre-image range
  ``|ρ n + d| = sqrt(ρ² + 2 ρ (n·d) + |d|²)`` crosses the source range edge ``R`` at
  ``ρ = -(n·d) ± sqrt((n·d)² - |d|² + R²)``, so the ray segment inside ``c_i`` is cut
  there, and each piece carries its exact share ``(ρ_hi³ - ρ_lo³) / (r_{i+1}³ - r_i³)`` of
  the node's volume. The piece's source sector is taken at its volume midpoint (the only
  approximation along the ray: a piece whose pre-image crosses a sector edge, which only
  happens at ranges comparable to ``|d|``).

Integrating over the destination (rather than scattering source points) keeps the row sum
``covered_i = Σ_m w_im`` — the fraction of ``c_i`` whose pre-image lies in the map — within
``[0, 1]`` even where tiny near-range cells receive from large ones; the part
``1 - covered_i`` enters from outside the map and takes the prior.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.sparse as sp

from fewbeam.map import PolarGrid

__all__ = ["SparseOperator", "ray_directions", "translation_operator"]


@dataclass(frozen=True, eq=False)
class SparseOperator:
    """A propagation operator ``p' = W p`` over the flattened cells of a grid.

    Parameters
    ----------
    matrix
        ``W`` as CSR, shape ``(n_cells, n_cells)``, destination rows, source columns;
        entries are overlap fractions normalised by the destination volume.
    covered
        Row sums of ``W``, shape ``(n_cells,)``: the fraction of each destination cell
        that in-map sources cover.
    rows
        Row index of every stored entry, shape ``(nnz,)`` (for the union's segmented sums).
    """

    matrix: sp.csr_matrix
    covered: npt.NDArray[np.float64]
    rows: npt.NDArray[np.int64]

    @classmethod
    def from_csr(cls, matrix: sp.csr_matrix) -> SparseOperator:
        """Wrap a CSR matrix, computing its row sums and entry rows."""
        m = sp.csr_matrix(matrix)
        m.sum_duplicates()
        m.eliminate_zeros()
        covered = np.asarray(m.sum(axis=1), dtype=np.float64).reshape(-1)
        rows = np.repeat(np.arange(m.shape[0], dtype=np.int64), np.diff(m.indptr))
        return cls(m, covered, rows)


def ray_directions(grid: PolarGrid, quadrature_points: tuple[int, int]) -> npt.NDArray[np.float64]:
    """Unit vectors of the angular quadrature nodes of every sector, ``(n_az, n_el, Q, 3)``.

    ``Q = n_az_nodes * n_el_nodes``; nodes are midpoints of equal parts of each sector in
    azimuth and in ``sin(el)``, so each carries the volume fraction ``1 / Q``. Body frame
    (x forward, y starboard, z down).
    """
    qa, qe = quadrature_points
    a = grid.azimuth_edges_rad
    s = np.sin(grid.elevation_edges_rad)
    ta = (np.arange(qa) + 0.5) / qa
    te = (np.arange(qe) + 0.5) / qe
    az = a[:-1, None] + np.diff(a)[:, None] * ta[None, :]  # (n_az, qa)
    sn = s[:-1, None] + np.diff(s)[:, None] * te[None, :]  # (n_el, qe)
    cs = np.sqrt(1.0 - sn**2)
    A = az[:, None, :, None]
    S = sn[None, :, None, :]
    C = cs[None, :, None, :]
    x = C * np.cos(A)
    y = C * np.sin(A)
    z = -S * np.ones_like(A)
    out = np.stack(np.broadcast_arrays(x, y, z), axis=-1)  # (n_az, n_el, qa, qe, 3)
    return out.reshape(grid.n_az, grid.n_el, qa * qe, 3)


def translation_operator(
    grid: PolarGrid,
    displacement_m: npt.ArrayLike,
    quadrature_points: tuple[int, int] = (4, 4),
    rays: npt.NDArray[np.float64] | None = None,
) -> SparseOperator:
    """Overlap-fraction operator of a body-frame displacement of the vehicle.

    ``p'_i = Σ_m W[i, m] p_m`` with ``W[i, m] = V(c_i ∩ shift(c_m, -d)) / V(c_i)``
    (see the module docstring for the quadrature).

    Parameters
    ----------
    grid
        The polar grid.
    displacement_m
        Vehicle displacement ``d = v tau`` in the body frame (x fwd, y stbd, z down),
        shape ``(3,)`` (m).
    quadrature_points
        Angular midpoint nodes per sector, ``(azimuth, elevation)``.
    rays
        Precomputed :func:`ray_directions` for the same grid and nodes (a speed-up).

    Returns
    -------
    SparseOperator
        ``W`` with its covered fractions.

    Examples
    --------
    >>> from fewbeam.sonar import SonarGeometry
    >>> g = PolarGrid.from_geometry(SonarGeometry.single_beam(n_bins=4, max_range_m=4.0))
    >>> W = translation_operator(g, [0.5, 0.0, 0.0]).matrix.toarray()
    >>> [round(float(w), 3) for w in W[1]]      # bin 1 (1..2 m) receives from bins 1 and 2
    [0.0, 0.34, 0.66, 0.0]
    """
    d = np.asarray(displacement_m, dtype=np.float64).reshape(3)
    if rays is None:
        rays = ray_directions(grid, quadrature_points)
    n_az, n_el, q, _ = rays.shape
    n_sect = n_az * n_el
    n = rays.reshape(n_sect, q, 3)
    b = n @ d  # (S, Q)
    c = float(d @ d)
    dn = float(np.sqrt(c))
    R = grid.range_edges_m
    n_r = grid.n_r
    r_lo, r_hi = R[:-1], R[1:]
    first = np.searchsorted(R, r_lo - dn, side="left")
    last = np.searchsorted(R, r_hi + dn, side="right")
    k = int(np.max(last - first))
    e_idx = np.clip(first[:, None] + np.arange(k)[None, :], 0, n_r)  # (n_r, K)
    Re2 = R[e_idx] ** 2
    bb = b[:, :, None, None]
    disc = bb * bb - c + Re2[None, None, :, :]  # (S, Q, n_r, K)
    sq = np.sqrt(np.maximum(disc, 0.0))
    has = disc >= 0.0
    lo4 = np.broadcast_to(r_lo[None, None, :, None], disc.shape)
    roots = np.concatenate([np.where(has, -bb + sq, lo4), np.where(has, -bb - sq, lo4)], axis=-1)
    lo3 = r_lo[None, None, :, None]
    hi3 = r_hi[None, None, :, None]
    roots = np.clip(roots, lo3, hi3)
    ends = np.broadcast_to(np.stack([r_lo, r_hi], axis=-1)[None, None], (n_sect, q, n_r, 2))
    cuts = np.sort(np.concatenate([ends, roots], axis=-1), axis=-1)
    lo_c3 = cuts[..., :-1] ** 3
    hi_c3 = cuts[..., 1:] ** 3
    shell = (r_hi**3 - r_lo**3)[None, None, :, None]
    frac = (hi_c3 - lo_c3) / shell / q  # (S, Q, n_r, P)
    # Most pieces are empty (roots clipped onto a cell's own edges): locate only the others.
    nonempty = frac > 0.0
    frac = frac[nonempty]
    mid = np.cbrt(0.5 * (lo_c3[nonempty] + hi_c3[nonempty]))
    shape = nonempty.shape
    nx = np.broadcast_to(n[:, :, 0, None, None], shape)[nonempty]
    ny = np.broadcast_to(n[:, :, 1, None, None], shape)[nonempty]
    nz = np.broadcast_to(n[:, :, 2, None, None], shape)[nonempty]
    px = mid * nx + d[0]
    py = mid * ny + d[1]
    pz = mid * nz + d[2]
    rng = np.sqrt(px * px + py * py + pz * pz)
    src = grid.locate(rng, np.arctan2(py, px), np.arctan2(-pz, np.hypot(px, py)))
    dest = (
        np.arange(n_sect, dtype=np.int64)[:, None, None, None] * n_r
        + np.arange(n_r, dtype=np.int64)[None, None, :, None]
    )
    dest = np.broadcast_to(dest, shape)[nonempty]
    keep = src >= 0
    n_cells = grid.n_cells
    matrix = sp.csr_matrix(
        (frac[keep], (dest[keep], src[keep])), shape=(n_cells, n_cells), dtype=np.float64
    )
    return SparseOperator.from_csr(matrix)
