"""Extended targets as sets of scatterers: specular points and diffuse surface patches.

A wall 40 m long or a piling through the whole water column is not a point. At the ranges
a forward-looking sonar works at, the beams see it part by part: at each range bin the
part of its surface at that range, through each beam's pattern in that part's direction.
One echo at the closest point with the whole target's far-field strength (the compact
targets' model) puts a 40 m wall's plate return (100 dB re 1 m² and more) at one point
and leaves the rest of the wall silent, so that a vehicle that turns away from the closest
point sees open water ahead of it. This module describes a box or a cylinder seen from one
position as

- **specular points**, one per face (box) or one for the side (cylinder): the stationary
  point of the face (the foot of the perpendicular from the sonar) when it lies on the
  face, else the face's point nearest the sonar, with the face's far-field strength
  capped by the mirror limit of the near field. A rigid plane reflects the source's
  spherical wave from an image at twice the distance, ``I = I_0 / (2R)^2``, which is the
  echo of a point target of ``σ = R² / 4`` at range ``R``; a rigid cylinder of radius ``a``
  longer than its Fresnel zone returns ``σ = a R / 2`` (cylindrical spreading from a line;
  Urick 1983, ch. 9, the long-cylinder case). So::

      box face:   σ_spec = min((ab/λ)² sinc²(k a u_a) sinc²(k b u_b) cos²θ, R² / 4)
      cylinder:   σ_spec = min(σ_far(θ), a R / 2)

- **diffuse patches** of the surface turned to the sonar, each of area ``ΔA`` with
  Lambert's law ``σ = μ cos²θ ΔA`` (θ from the patch's normal; μ the target's
  ``diffuse_mu_db``, −27 dB for rough concrete, wood or fouled steel), at the patch's own
  position, so that a beam hears every part of the target in its footprint at that part's
  range. Patches are about ``patch_m`` on a side (coarser on large faces, at most
  ``max_patches`` per face).

Every scatterer carries a **group**: the patches of one ``tile_m`` × ``tile_m`` tile share
one, each specular point has its own. The simulator gives each group one complex
amplitude per bin and ping, shared by the beams (``docs/simulator.md``), so the parts of
a wall several metres apart fade independently, as the independent scatterers they are.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

__all__ = ["Scatterers", "box_scatterers", "cylinder_scatterers"]

#: Side of a diffuse patch (m) on faces small enough; larger faces use coarser patches.
PATCH_M = 0.25
#: Most diffuse patches per face (or cylinder side).
MAX_PATCHES = 600
#: Side of a tile of patches that fade together (m).
TILE_M = 4.0


@dataclass(frozen=True, eq=False)
class Scatterers:
    """Point scatterers that stand for an extended target seen from one position.

    Attributes
    ----------
    points_ned
        Positions (m, NED), ``(m, 3)``.
    sigma_m2
        Backscattering cross-section of each (m², linear), ``(m,)``.
    group
        Fading group of each, ``(m,)``, integers from 0.
    """

    points_ned: FloatArray
    sigma_m2: FloatArray
    group: IntArray

    @property
    def n_groups(self) -> int:
        """Number of fading groups."""
        return int(self.group.max()) + 1 if self.group.size else 0


def _sinc(x: FloatArray | float) -> FloatArray:
    return np.asarray(np.sinc(np.asarray(x) / math.pi))


def _grid(length: float, patch: float) -> tuple[FloatArray, float]:
    """Patch centres across ``[-length/2, length/2]`` and the patch size actually used."""
    n = max(1, math.ceil(length / patch))
    step = length / n
    centres: FloatArray = (np.arange(n, dtype=np.float64) + 0.5) * step - 0.5 * length
    return centres, step


def box_scatterers(
    centre: FloatArray,
    rotation: FloatArray,
    half_extents: FloatArray,
    diffuse_mu_db: float,
    sonar_ned: FloatArray,
    wavelength_m: float,
    max_range_m: float,
) -> Scatterers:
    """The faces of a box turned to the sonar, as specular points and diffuse patches.

    ``rotation`` has the box's axes as columns (body-of-box to NED).
    """
    k = 2.0 * math.pi / wavelength_m
    mu = 10.0 ** (diffuse_mu_db / 10.0)
    points: list[FloatArray] = []
    sigmas: list[FloatArray] = []
    groups: list[IntArray] = []
    next_group = 0
    sides = 2.0 * half_extents
    for axis in range(3):
        ia, ib = [i for i in range(3) if i != axis]
        a, b = float(sides[ia]), float(sides[ib])
        e_a, e_b = rotation[:, ia], rotation[:, ib]
        for sign in (-1.0, 1.0):
            normal = sign * rotation[:, axis]
            face_c = centre + half_extents[axis] * normal
            height = float((sonar_ned - face_c) @ normal)
            if height <= 0.0:
                continue  # the face looks away from the sonar
            rel = sonar_ned - face_c
            u, v = float(rel @ e_a), float(rel @ e_b)
            foot = face_c + min(max(u, -a / 2), a / 2) * e_a + min(max(v, -b / 2), b / 2) * e_b
            r_spec = float(np.linalg.norm(sonar_ned - foot))
            if r_spec <= max_range_m:
                d = (sonar_ned - foot) / r_spec  # to the sonar
                cos_t = abs(float(d @ normal))
                far = (a * b / wavelength_m) ** 2 * cos_t**2
                far *= float(_sinc(k * a * float(d @ e_a))) ** 2
                far *= float(_sinc(k * b * float(d @ e_b))) ** 2
                points.append(foot[None, :])
                sigmas.append(np.array([min(far, 0.25 * r_spec**2)]))
                groups.append(np.array([next_group]))
                next_group += 1
            # Diffuse patches.
            patch = max(PATCH_M, math.sqrt(a * b / MAX_PATCHES))
            ca, step_a = _grid(a, patch)
            cb, step_b = _grid(b, patch)
            ga, gb = np.meshgrid(ca, cb, indexing="ij")
            pts = face_c + ga.reshape(-1, 1) * e_a + gb.reshape(-1, 1) * e_b
            to_sonar = sonar_ned - pts
            dist = np.linalg.norm(to_sonar, axis=1)
            keep = dist <= max_range_m
            if not keep.any():
                continue
            pts, to_sonar, dist = pts[keep], to_sonar[keep], dist[keep]
            cos_t = np.clip((to_sonar @ normal) / dist, 0.0, 1.0)
            points.append(pts)
            sigmas.append(mu * cos_t**2 * step_a * step_b)
            ta = np.floor((ga.reshape(-1)[keep] + a / 2) / TILE_M).astype(np.int64)
            tb = np.floor((gb.reshape(-1)[keep] + b / 2) / TILE_M).astype(np.int64)
            nb = math.ceil(b / TILE_M) + 1
            tile = ta * nb + tb
            _, local = np.unique(tile, return_inverse=True)
            groups.append(next_group + local.astype(np.int64))
            next_group += int(local.max()) + 1
    return _stack(points, sigmas, groups)


def cylinder_scatterers(
    centre: FloatArray,
    axis: FloatArray,
    length_m: float,
    radius_m: float,
    far_sigma_m2: float,
    diffuse_mu_db: float,
    sonar_ned: FloatArray,
    max_range_m: float,
) -> Scatterers | None:
    """The side of a cylinder turned to the sonar (``None`` beyond its ends: the caller's
    point model applies, the end cap facing the sonar).

    ``far_sigma_m2`` is the cylinder's far-field cross-section towards the sonar.
    """
    half = 0.5 * length_m
    rel = sonar_ned - centre
    s0 = float(rel @ axis)
    radial = rel - s0 * axis
    rho = float(np.linalg.norm(radial))
    if abs(s0) > half or rho <= radius_m:
        return None
    w = radial / rho
    foot = centre + s0 * axis + radius_m * w
    r_spec = rho - radius_m
    points: list[FloatArray] = []
    sigmas: list[FloatArray] = []
    groups: list[IntArray] = []
    next_group = 0
    if r_spec <= max_range_m:
        points.append(foot[None, :])
        sigmas.append(np.array([min(far_sigma_m2, 0.5 * radius_m * r_spec)]))
        groups.append(np.array([0]))
        next_group = 1
    # Diffuse patches over the half of the side turned to the sonar (φ in ±90° about w).
    mu = 10.0 ** (diffuse_mu_db / 10.0)
    arc = math.pi * radius_m
    patch = max(PATCH_M, math.sqrt(length_m * arc / MAX_PATCHES))
    cl, step_l = _grid(length_m, patch)
    n_phi = max(3, math.ceil(arc / patch))
    phi = (np.arange(n_phi) + 0.5) * (math.pi / n_phi) - 0.5 * math.pi
    step_phi = math.pi * radius_m / n_phi
    binormal = np.cross(axis, w)
    normals = np.cos(phi)[:, None] * w + np.sin(phi)[:, None] * binormal  # (n_phi, 3)
    gl, gp = np.meshgrid(cl, np.arange(n_phi), indexing="ij")
    n_all = normals[gp.reshape(-1)]
    pts = centre + gl.reshape(-1, 1) * axis + radius_m * n_all
    to_sonar = sonar_ned - pts
    dist = np.linalg.norm(to_sonar, axis=1)
    cos_t = np.einsum("ij,ij->i", to_sonar, n_all) / dist
    keep = (dist <= max_range_m) & (cos_t > 0.0)
    if keep.any():
        points.append(pts[keep])
        sigmas.append(mu * cos_t[keep] ** 2 * step_l * step_phi)
        tile = np.floor((gl.reshape(-1)[keep] + half) / TILE_M).astype(np.int64)
        _, local = np.unique(tile, return_inverse=True)
        groups.append(next_group + local.astype(np.int64))
    return _stack(points, sigmas, groups)


def _stack(
    points: list[FloatArray], sigmas: list[FloatArray], groups: list[IntArray]
) -> Scatterers:
    if not points:
        return Scatterers(np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=np.int64))
    return Scatterers(
        np.concatenate(points), np.concatenate(sigmas), np.concatenate(groups).astype(np.int64)
    )
