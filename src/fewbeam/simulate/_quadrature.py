"""Beam patterns on arbitrary directions, the per-beam angular quadrature and range binning.

Private module of :mod:`fewbeam.simulate`. Everything here depends on the sonar geometry
and acoustics only, never on the pose, so :class:`~fewbeam.simulate.PingSimulator` builds
it once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fewbeam.sonar import BeamPatterns

__all__ = ["Quadrature", "beam_quadrature", "box_bin_means"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True, eq=False)
class Quadrature:
    """A fixed angular quadrature per beam in its own frame.

    Attributes
    ----------
    directions
        Cell-centre unit vectors in the body frame, ``(n_beams, n_q, 3)``.
    tangent_theta, tangent_phi
        The cells' extents as vectors (``∂d/∂θ Δθ`` and ``∂d/∂φ Δφ``), ``(n_beams, n_q, 3)``.
    weights_sr
        Two-way pattern times solid angle, ``b(d)² ΔΩ`` (sr), ``(n_beams, n_q)``.
    """

    directions: FloatArray
    tangent_theta: FloatArray
    tangent_phi: FloatArray
    weights_sr: FloatArray

    @property
    def n_points(self) -> int:
        """Cells per beam."""
        return int(self.weights_sr.shape[1])


def _theta_edges(ka: float, x_fine: float, dx: float, coarse_step_rad: float) -> FloatArray:
    """Ring edges in θ: uniform in ``x = ka sin θ`` to ``x_fine``, then coarse steps to 90°."""
    s_fine = min(x_fine / ka, 1.0)
    n_fine = max(math.ceil(x_fine / dx), 4)
    fine = np.arcsin(np.linspace(0.0, s_fine, n_fine + 1))
    theta_f = float(fine[-1])
    rest = math.pi / 2 - theta_f
    if rest <= 1e-9:
        return fine
    n_coarse = max(math.ceil(rest / coarse_step_rad), 1)
    coarse = np.linspace(theta_f, math.pi / 2, n_coarse + 1)[1:]
    return np.concatenate([fine, coarse])


def beam_quadrature(
    patterns: BeamPatterns,
    *,
    x_fine: float = 11.0,
    dx: float = 0.45,
    coarse_step_rad: float = math.radians(6.0),
    n_phi: int = 24,
) -> Quadrature:
    """Polar cells around each beam's axis, covering its front half-space.

    Rings are uniform in ``x = ka sin θ`` (with ``ka`` the geometric mean of the beam's two
    ``ka``) up to ``x_fine`` (the main lobe and the first two side lobes), then
    ``coarse_step_rad`` wide to 90°; each ring has ``n_phi`` cells. All beams get the same
    number of cells so that a pose costs a few array operations on ``(n_beams, n_q)``.
    """
    n_beams = patterns.axes.shape[0]
    ka_geo = np.sqrt(patterns.ka_az * patterns.ka_el)
    edges = [_theta_edges(float(k), x_fine, dx, coarse_step_rad) for k in ka_geo]
    n_rings = max(len(e) for e in edges) - 1
    # Pad shorter ring lists by splitting their last ring so every beam has n_rings rings.
    padded = []
    for e in edges:
        while len(e) - 1 < n_rings:
            widths = np.diff(e)
            k = int(np.argmax(widths))
            e = np.insert(e, k + 1, 0.5 * (e[k] + e[k + 1]))
        padded.append(e)
    th_edges = np.array(padded)  # (n_beams, n_rings + 1)
    th_lo, th_hi = th_edges[:, :-1], th_edges[:, 1:]
    th = 0.5 * (th_lo + th_hi)  # (n_beams, n_rings)
    dth = th_hi - th_lo
    dphi = 2.0 * math.pi / n_phi
    phi = (np.arange(n_phi) + 0.5) * dphi
    # (n_beams, n_rings, n_phi)
    st, ct = np.sin(th)[:, :, None], np.cos(th)[:, :, None]
    cp, sp = np.cos(phi)[None, None, :], np.sin(phi)[None, None, :]
    u0 = patterns.axes[:, 0][:, None, None, :]
    ea = patterns.axes[:, 1][:, None, None, :]
    ee = patterns.axes[:, 2][:, None, None, :]
    radial = cp[..., None] * ea + sp[..., None] * ee
    d = ct[..., None] * u0 + st[..., None] * radial
    t_th = (-st[..., None] * u0 + ct[..., None] * radial) * dth[:, :, None, None]
    t_ph = st[..., None] * (-sp[..., None] * ea + cp[..., None] * ee) * dphi
    solid = (np.cos(th_lo) - np.cos(th_hi))[:, :, None] * dphi * np.ones_like(cp)
    c1 = st * cp
    c2 = st * sp
    b = patterns._pattern(
        np.broadcast_to(ct, c1.shape).reshape(n_beams, -1),
        c1.reshape(n_beams, -1),
        c2.reshape(n_beams, -1),
    )
    w = b * b * solid.reshape(n_beams, -1)
    out = Quadrature(
        d.reshape(n_beams, -1, 3).copy(),
        t_th.reshape(n_beams, -1, 3).copy(),
        t_ph.reshape(n_beams, -1, 3).copy(),
        w,
    )
    for a in (out.directions, out.tangent_theta, out.tangent_phi, out.weights_sr):
        a.flags.writeable = False
    return out


def box_bin_means(
    rows: IntArray,
    start_bins: FloatArray,
    stop_bins: FloatArray,
    mass: FloatArray,
    n_rows: int,
    n_bins: int,
) -> FloatArray:
    """Spread each mass uniformly over ``[start, stop)`` (in bin units) and sum per bin.

    Returns ``(n_rows, n_bins)`` with ``out[r, k] = Σ mass · |[start, stop) ∩ [k, k+1)| /
    (stop - start)`` over the contributions of row ``r``. Exact, O(m + n_rows n_bins): the
    cumulative mass at edge k is ``k S0(k) - S1(k)`` with ``S0``, ``S1`` prefix sums of the
    slope changes ``±mass / (stop - start)`` and of slope change times position.
    """
    width = stop_bins - start_bins
    s = mass / width
    pos = np.concatenate([start_bins, stop_bins])
    slope = np.concatenate([s, -s])
    row2 = np.concatenate([rows, rows])
    idx = np.minimum(np.floor(pos).astype(np.int64) + 1, n_bins + 1)
    idx = np.maximum(idx, 0)
    flat = row2 * (n_bins + 2) + idx
    size = n_rows * (n_bins + 2)
    s0 = np.bincount(flat, weights=slope, minlength=size).reshape(n_rows, n_bins + 2)
    s1 = np.bincount(flat, weights=slope * pos, minlength=size).reshape(n_rows, n_bins + 2)
    s0 = np.cumsum(s0[:, : n_bins + 1], axis=1)
    s1 = np.cumsum(s1[:, : n_bins + 1], axis=1)
    k = np.arange(n_bins + 1, dtype=np.float64)
    cum = k * s0 - s1
    out: FloatArray = np.diff(cum, axis=1)
    return out
