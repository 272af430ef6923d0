"""Rotation operators: overlap fractions of angular sectors in the same range ring.

A yaw by ``θ = r tau`` (positive to starboard) moves the content at azimuth ``a`` to
``a - θ``; a pitch by ``φ = q tau`` (positive nose up) moves the content at elevation
``e`` to ``e - φ`` (the paper's decoupled approximation: exact for yaw about body z, and
for pitch in the vertical plane). Ranges are unchanged, so the overlap of cells in
different rings is zero [Motion Model, rotational overlap]. For destination sector
``[b_0, b_1]`` and source sector ``[a_0, a_1]`` the weight is the fraction of the
destination's volume covered by the shifted source::

    yaw:   w = |[b_0, b_1] ∩ [a_0 - θ, a_1 - θ]| / (b_1 - b_0)
    pitch: w = Δsin([b_0, b_1] ∩ [a_0 - φ, a_1 - φ]) / (sin b_1 - sin b_0)

(the volume element is ``cos(el) del``, hence ``sin`` in elevation). The paper divides by
the source width; for equal sectors both agree, and dividing by the destination keeps the
covered fraction of a destination (a row sum) within ``[0, 1]``, the remainder taking the
prior as in translation.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import numpy.typing as npt

__all__ = ["sector_overlap", "sector_overlaps"]


def sector_overlap(
    edges_rad: npt.ArrayLike,
    shift_rad: float,
    measure: Literal["angle", "sine"] = "angle",
) -> npt.NDArray[np.float64]:
    """Weights ``W[dest, src]`` of sector content shifted by ``-shift_rad``.

    Parameters
    ----------
    edges_rad
        Increasing sector edges, shape ``(n + 1,)`` (rad).
    shift_rad
        Rotation of the vehicle over the interval (yaw ``r tau`` or pitch ``q tau``, rad).
    measure
        ``"angle"`` for azimuth, ``"sine"`` for elevation (volume ``∝ Δ sin el``).

    Returns
    -------
    ndarray
        Shape ``(n, n)``; each row sums to the covered fraction of that destination.

    Examples
    --------
    >>> e = np.radians([-15.0, -5.0, 5.0, 15.0])
    >>> sector_overlap(e, np.radians(5.0)).round(3).tolist()
    [[0.5, 0.5, 0.0], [0.0, 0.5, 0.5], [0.0, 0.0, 0.5]]
    """
    out: npt.NDArray[np.float64] = sector_overlaps(
        edges_rad, np.array([float(shift_rad)]), measure
    )[0]
    return out


def sector_overlaps(
    edges_rad: npt.ArrayLike,
    shifts_rad: npt.ArrayLike,
    measure: Literal["angle", "sine"] = "angle",
) -> npt.NDArray[np.float64]:
    """:func:`sector_overlap` for many shifts at once, shape ``(n_shifts, n, n)``."""
    e = np.asarray(edges_rad, dtype=np.float64)
    t = np.asarray(shifts_rad, dtype=np.float64).reshape(-1, 1, 1)
    lo = np.maximum(e[None, :-1, None], e[None, None, :-1] - t)
    hi = np.minimum(e[None, 1:, None], e[None, None, 1:] - t)
    if measure == "sine":
        width = np.sin(e[1:]) - np.sin(e[:-1])
        num = np.sin(hi) - np.sin(np.minimum(lo, hi))
    else:
        width = np.diff(e)
        num = hi - np.minimum(lo, hi)
    out: npt.NDArray[np.float64] = np.clip(num / width[None, :, None], 0.0, 1.0)
    return out
