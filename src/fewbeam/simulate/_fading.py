"""Cross-beam fading: overlapping beams fade together (private module of ``simulate``).

Each beam b and bin k receives the complex baseband amplitude

    s_bk = Σ_t sqrt(E_btk) a_tk + r_bk + n_bk,        I_bk = |s_bk|²,

with ``E_btk`` the expected echo of target t, ``a_tk`` one complex amplitude per target and
bin shared by every beam (the beams see the same scatterer, each through its own two-way
gain), ``r_k`` circular complex Gaussian reverberation with covariance
``C_k[b, c] = ρ_bc(k) sqrt(R_bk R_ck)`` and ``n_bk`` independent receiver and ambient noise.
The complex correlation of two beams over a population of scatterers is the overlap of
their two-way amplitude patterns (the one-way intensity patterns ``b_b``) weighted by the
scattered power density ``σ``:

    ρ_bc = ∫ b_b b_c σ dΩ / sqrt(∫ b_b² σ dΩ ∫ b_c² σ dΩ).

The phase centres of the beams are taken to coincide (the few-centimetre transducers of a
low-cost sonar sit side by side; a baseline would add a phase ``2 k Δx·d`` and lower
``|ρ|``).

Every ``ρ`` here is a Gram matrix ``Σ_j w_j v_j v_jᵀ`` over one set of directions ``d_j``
with weights ``w_j >= 0`` and ``v_j = (b_1(d_j), ..., b_n(d_j))``, so it is positive
semi-definite by construction and its Cholesky factor always exists (with the noise added).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from fewbeam.sonar import BeamPatterns

__all__ = [
    "CROSS_BEAM_FADINGS",
    "FLUCTUATIONS",
    "CrossBeamFading",
    "Fluctuation",
    "RingGram",
    "background_factor",
    "correlated_intensity",
    "edge_grams",
    "gram_correlation",
    "ring_gram",
]

FloatArray = npt.NDArray[np.float64]

#: Target fluctuation models of :meth:`~fewbeam.simulate.PingSimulator.simulate_ping`.
Fluctuation = Literal["rayleigh", "steady", "swerling1"]
FLUCTUATIONS: tuple[str, ...] = ("rayleigh", "steady", "swerling1")

#: Cross-beam fading models of :class:`~fewbeam.simulate.PingSimulator`.
CrossBeamFading = Literal["correlated", "independent"]
CROSS_BEAM_FADINGS: tuple[str, ...] = ("correlated", "independent")

#: Smallest eigenvalue kept when round-off has made a bin's correlation matrix indefinite
#: (it is positive semi-definite by construction, and the noise makes it definite).
_EIGEN_FLOOR = 1e-12

_SQRT_HALF = math.sqrt(0.5)


@dataclass(frozen=True, eq=False)
class RingGram:
    """Pattern Gram matrices accumulated over cones around one direction.

    Attributes
    ----------
    axis
        The cones' axis, a body-frame unit vector, ``(3,)``.
    theta_step_rad
        Width of a ring: ring i spans ``[i, i + 1] · theta_step_rad`` from the axis.
    cumulative
        ``G[i] = ∫ v vᵀ dΩ`` over the cap within ``i · theta_step_rad`` of the axis,
        ``(n_rings + 1, n_beams, n_beams)`` (sr), ``v`` the beams' one-way intensity
        patterns; ``G[0] = 0``.
    rings
        ``G[i + 1] - G[i]``, ``(n_rings, n_beams, n_beams)``.
    """

    axis: FloatArray
    theta_step_rad: float
    cumulative: FloatArray
    rings: FloatArray


def ring_gram(
    patterns: BeamPatterns,
    axis: FloatArray,
    *,
    theta_max_rad: float = 0.5 * math.pi,
    n_rings: int = 90,
    arc_step_rad: float = math.radians(2.0),
) -> RingGram:
    """The patterns' Gram matrices on rings around ``axis`` (see :class:`RingGram`).

    Ring i is sampled at ``max(8, ceil(2π sin θ_i / arc_step_rad))`` equally spaced
    azimuths around the axis, each with its share of the ring's solid angle
    ``2π (cos θ_i - cos θ_{i+1})``.

    Parameters
    ----------
    patterns
        The beams.
    axis
        Unit vector (body frame), ``(3,)``.
    theta_max_rad
        Angle from the axis the rings reach (π/2 for a plane's side, π for the sphere).
    n_rings, arc_step_rad
        Rings, and the largest spacing of their samples along the ring.
    """
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    helper = np.eye(3)[int(np.argmin(np.abs(a)))]
    e1 = np.cross(a, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    step = theta_max_rad / n_rings
    edges = np.arange(n_rings + 1) * step
    centre = edges[:-1] + 0.5 * step
    counts = np.maximum(8, np.ceil(2.0 * math.pi * np.sin(centre) / arc_step_rad)).astype(int)
    ring = np.repeat(np.arange(n_rings), counts)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    phi = 2.0 * math.pi * (np.arange(ring.size) - start[ring] + 0.5) / counts[ring]
    st, ct = np.sin(centre[ring]), np.cos(centre[ring])
    d = (
        ct[:, None] * a[None, :]
        + (st * np.cos(phi))[:, None] * e1[None, :]
        + (st * np.sin(phi))[:, None] * e2[None, :]
    )
    solid = 2.0 * math.pi * (np.cos(edges[:-1]) - np.cos(edges[1:])) / counts
    v = patterns.one_way(d) * np.sqrt(solid[ring])[None, :]  # (n_beams, n_points)
    n_beams = v.shape[0]
    cumulative = np.zeros((n_rings + 1, n_beams, n_beams))
    for i, (s0, n) in enumerate(zip(start, counts, strict=True)):
        block = v[:, s0 : s0 + n]
        cumulative[i + 1] = cumulative[i] + block @ block.T
    rings = np.diff(cumulative, axis=0)
    for arr in (cumulative, rings, a):
        arr.flags.writeable = False
    return RingGram(a, step, cumulative, rings)


def gram_correlation(gram: FloatArray) -> FloatArray:
    """``X_bc / sqrt(X_bb X_cc)`` over the last two axes, with a unit diagonal.

    Rows whose diagonal is 0 (no scatterer seen) get 0 off the diagonal, so the result
    stays positive semi-definite.
    """
    d = np.sqrt(np.maximum(np.diagonal(gram, axis1=-2, axis2=-1), 0.0))
    scale = np.divide(1.0, d, out=np.zeros_like(d), where=d > 0.0)
    rho: FloatArray = gram * scale[..., :, None] * scale[..., None, :]
    n = rho.shape[-1]
    idx = np.arange(n)
    rho[..., idx, idx] = 1.0
    return rho


def edge_grams(table: RingGram, distance_m: float, edges_m: FloatArray) -> FloatArray:
    """Pattern Grams over a plane's scatterers between consecutive ranges.

    A plane at perpendicular distance ``h`` along the table's axis holds, between ranges
    ``r0 < r1``, the scatterers of directions ``arccos(h / r0) <= θ <= arccos(h / r1)`` from
    its normal: a ring of constant grazing angle, along which the scattering law and the
    spreading are constant. Its Gram is ``G(θ1) - G(θ0)``, with ``G`` interpolated linearly
    inside a ring (so still a non-negative sum of ring Grams).

    Parameters
    ----------
    table
        :func:`ring_gram` around the plane's normal.
    distance_m
        ``h`` (m).
    edges_m
        Increasing ranges (m), ``(n + 1,)``.

    Returns
    -------
    numpy.ndarray
        ``(n, n_beams, n_beams)`` (sr), one Gram per interval; only its correlation matters.
    """
    u = distance_m / np.maximum(edges_m, distance_m)
    pos = np.arccos(np.minimum(u, 1.0)) / table.theta_step_rad
    n_rings = table.rings.shape[0]
    i = np.minimum(pos.astype(np.int64), n_rings - 1)
    f = np.minimum(pos - i, 1.0)[:, None, None]
    at = table.cumulative[i] + f * table.rings[i]
    out: FloatArray = at[1:] - at[:-1]
    return out


def background_factor(powers: FloatArray, grams: FloatArray, noise: FloatArray) -> FloatArray:
    """Factor of each bin's background covariance, ``(n_bins, n_beams, n_beams)``.

    Parameters
    ----------
    powers
        Mean power of each reverberation component (µPa²), ``(n_parts, n_beams, n_bins)``.
    grams
        A Gram of the patterns over each component's scatterers in each bin,
        ``(n_parts, n_bins, n_beams, n_beams)``, whose correlation
        ``ρ = X_bc / sqrt(X_bb X_cc)`` is the component's (a zero diagonal: uncorrelated).
    noise
        Independent noise per beam (µPa²), ``(n_beams,)``, > 0.

    Returns
    -------
    numpy.ndarray
        ``F`` with ``z @ F[k]`` (``z`` a row of standard normals) one quadrature of the bin's
        background: ``F[k]ᵀ F[k] = C_k / 2``, ``C_k = Σ D ρ D + diag(noise)``,
        ``D = diag(sqrt R)``. Its diagonal is exactly the expected background power.
    """
    r = np.maximum(powers, 0.0).transpose(0, 2, 1)  # (n_parts, n_bins, n_beams)
    d = np.diagonal(grams, axis1=-2, axis2=-1)
    scale = np.sqrt(0.5 * r / np.where(d > 0.0, d, np.inf))  # 0 where no scatterer is seen
    half = np.einsum("pkb,pkbc,pkc->kbc", scale, grams, scale)  # C / 2
    idx = np.arange(half.shape[-1])
    half[:, idx, idx] = 0.5 * (r.sum(axis=0) + noise[None, :])
    try:
        out: FloatArray = np.linalg.cholesky(half, upper=True)
    except np.linalg.LinAlgError:
        out = np.swapaxes(_clipped_cholesky(half), -1, -2)
    out.flags.writeable = False
    return out


def _clipped_cholesky(cov: FloatArray) -> FloatArray:
    """Cholesky factors after clipping the correlation's eigenvalues at ``_EIGEN_FLOOR``.

    Only round-off can make a positive definite sum fail; this keeps the diagonal.
    """
    d = np.sqrt(np.diagonal(cov, axis1=-2, axis2=-1))
    rho = cov / d[..., :, None] / d[..., None, :]
    lam, vec = np.linalg.eigh(rho)
    clipped = (vec * np.maximum(lam, _EIGEN_FLOOR)[..., None, :]) @ np.swapaxes(vec, -1, -2)
    fixed = (
        gram_correlation(np.asarray(clipped, dtype=np.float64)) * d[..., :, None] * d[..., None, :]
    )
    chol: FloatArray = np.asarray(np.linalg.cholesky(fixed), dtype=np.float64)
    return chol


def correlated_intensity(
    factor: FloatArray,
    echoes: FloatArray,
    boats: FloatArray,
    fluctuation: Fluctuation,
    rng: np.random.Generator,
) -> FloatArray:
    """One draw of ``|s|²`` (µPa²), ``(n_beams, n_bins)``.

    Parameters
    ----------
    factor
        :func:`background_factor`: reverberation and independent noise.
    echoes
        Expected echo power per target (µPa²), ``(n_targets, n_beams, n_bins)``.
    boats
        Boat noise power per boat heard (µPa²), ``(n_boats, n_beams)``: a point source, so one
        complex amplitude per boat and bin, shared by the beams like an echo.
    fluctuation
        The targets' amplitude ``a``: ``"rayleigh"`` ``CN(0, 1)`` per target and bin;
        ``"steady"`` ``|a| = 1`` with a uniform phase per target and bin; ``"swerling1"``
        ``CN(0, 1)`` once per target and ping.
    rng
        Source of every draw: background, then echoes, then boats.
    """
    n_bins, _, n_beams = factor.shape
    s = rng.standard_normal((n_bins, 2, n_beams)) @ factor  # (n_bins, 2, n_beams), owned
    live = echoes[echoes.any(axis=(1, 2))]
    if live.shape[0]:
        n_t = live.shape[0]
        cols = np.flatnonzero(live.any(axis=(0, 1)))  # the few bins an echo reaches
        amp = np.sqrt(live[:, :, cols])  # (n_t, n_beams, n_cols)
        n_c = cols.size
        if fluctuation == "rayleigh":
            a = _SQRT_HALF * rng.standard_normal((2, n_t, n_c))
        elif fluctuation == "steady":
            phase = rng.uniform(0.0, 2.0 * math.pi, (n_t, n_c))
            a = np.stack([np.cos(phase), np.sin(phase)])
        else:
            a = np.broadcast_to(_SQRT_HALF * rng.standard_normal((2, n_t, 1)), (2, n_t, n_c))
        s[cols] += np.einsum("tbc,itc->cib", amp, a)
    if boats.shape[0]:
        beta = _SQRT_HALF * rng.standard_normal((boats.shape[0], n_bins, 2))
        s += np.einsum("mki,mb->kib", beta, np.sqrt(boats))
    out: FloatArray = np.einsum("kib,kib->bk", s, s)
    return out
