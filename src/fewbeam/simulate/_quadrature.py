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

from fewbeam.acoustics import (
    piston_beam_pattern,
    piston_directivity_index_db,
    piston_ka_from_beamwidth,
)
from fewbeam.sonar import SonarGeometry

__all__ = ["BeamPatterns", "Quadrature", "beam_quadrature", "box_bin_means"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True, eq=False)
class BeamPatterns:
    """Each beam as a piston, with an orthonormal frame around its axis.

    A beam of widths ``w_az`` and ``w_el`` (full widths at the geometry's two-way contour)
    is a piston with ``ka_az = piston_ka_from_beamwidth(w_az, contour, two_way=True)`` and
    likewise ``ka_el``. For a direction with cosines ``(c0, c1, c2)`` on the beam's axis,
    its azimuth and its elevation unit vectors, the one-way pattern is the piston's at
    ``x = sqrt((ka_az c1)² + (ka_el c2)²)`` (an elliptical piston; exact for the circular
    beams of the prototype) and 0 behind the baffle (``c0 <= 0``).
    """

    axes: FloatArray  # (n_beams, 3, 3): rows u0, e_az, e_el, body frame
    ka_az: FloatArray  # (n_beams,)
    ka_el: FloatArray  # (n_beams,)
    directivity_index_db: FloatArray  # (n_beams,)

    @classmethod
    def from_geometry(cls, geometry: SonarGeometry) -> BeamPatterns:
        """Pistons matching each beam's widths at the geometry's contour."""
        axes = np.empty((geometry.n_beams, 3, 3))
        for i, b in enumerate(geometry.beams):
            ca, sa = math.cos(b.azimuth_rad), math.sin(b.azimuth_rad)
            ce, se = math.cos(b.elevation_rad), math.sin(b.elevation_rad)
            axes[i, 0] = (ce * ca, ce * sa, -se)
            axes[i, 1] = (-sa, ca, 0.0)
            axes[i, 2] = (-se * ca, -se * sa, -ce)
        w_az = np.array([b.azimuth_width_rad for b in geometry.beams])
        w_el = np.array([b.elevation_width_rad for b in geometry.beams])
        ka_az = np.asarray(piston_ka_from_beamwidth(w_az, geometry.contour_db, two_way=True))
        ka_el = np.asarray(piston_ka_from_beamwidth(w_el, geometry.contour_db, two_way=True))
        di = np.asarray(piston_directivity_index_db(np.sqrt(ka_az * ka_el)), dtype=np.float64)
        for a in (axes, ka_az, ka_el, di):
            a.flags.writeable = False
        return cls(axes, ka_az.astype(np.float64), ka_el.astype(np.float64), di.reshape(-1))

    def one_way(self, directions_body: FloatArray) -> FloatArray:
        """One-way intensity pattern of every beam, shape ``(n_beams, m)``.

        ``directions_body`` are unit vectors, shape ``(m, 3)``.
        """
        c = np.einsum("bij,mj->bim", self.axes, directions_body)
        return self._pattern(c[:, 0], c[:, 1], c[:, 2])

    def _pattern(self, c0: FloatArray, c1: FloatArray, c2: FloatArray) -> FloatArray:
        ka_az = self.ka_az[:, None]
        ka_el = self.ka_el[:, None]
        big = np.maximum(ka_az, ka_el)
        x = np.sqrt((ka_az * c1) ** 2 + (ka_el * c2) ** 2)
        s = np.clip(x / big, 0.0, 1.0)
        b = np.asarray(piston_beam_pattern(big, np.arcsin(s)), dtype=np.float64)
        out: FloatArray = np.where(c0 > 0.0, b, 0.0)
        return out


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
