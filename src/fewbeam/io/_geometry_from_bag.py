"""Map the beam directions and ranges of a bag to a :class:`fewbeam.SonarGeometry`."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import numpy.typing as npt

from fewbeam.errors import FewbeamError, FileFormatError
from fewbeam.sonar import Beam, SonarGeometry

__all__ = ["fan_widths_from_centres", "geometry_from_directions", "match_geometry"]

#: Angle (rad) within which a beam counts as lying in the horizontal / vertical plane.
PLANE_TOL_RAD = 1e-6


def _bins(ranges_m: npt.NDArray[np.float64], src: Path) -> tuple[int, float, float]:
    """Number of bins, far edge and worst deviation of ``ranges_m`` from ``(i + 1/2) l``."""
    n = int(ranges_m.shape[0])
    step = float(ranges_m[-1] - ranges_m[0]) / (n - 1) if n > 1 else 2.0 * float(ranges_m[0])
    if not step > 0:
        raise FileFormatError("ranges must increase", path=str(src))
    centres = (np.arange(n) + 0.5) * step
    return n, n * step, float(np.max(np.abs(centres - ranges_m)))


def match_geometry(
    geometry: SonarGeometry,
    dirs_body: npt.NDArray[np.float64],
    ranges_m: npt.NDArray[np.float64],
    tol_rad: float,
    src: Path,
) -> npt.NDArray[np.int64]:
    """Row of the bag's beams for each beam of ``geometry`` (so ``rows[order]`` is in its order).

    Raises
    ------
    FileFormatError
        Different beam or bin counts, a beam of the bag farther than ``tol_rad`` from every
        beam of ``geometry``, two bag beams matching one, or bin centres off by more than a
        hundredth of a bin.
    """
    n_bag = dirs_body.shape[0]
    if n_bag != geometry.n_beams:
        raise FileFormatError(
            f"the bag has {n_bag} beams, the geometry {geometry.n_beams}", path=str(src)
        )
    if ranges_m.shape[0] != geometry.n_bins:
        raise FileFormatError(
            f"the bag has {ranges_m.shape[0]} range bins, the geometry {geometry.n_bins}",
            path=str(src),
        )
    off = np.max(np.abs(ranges_m - geometry.bin_centres_m))
    if off > 0.01 * geometry.bin_length_m:
        raise FileFormatError(
            f"the bag's bin centres differ from the geometry's by up to {off:.4g} m",
            path=str(src),
        )
    unit = dirs_body / np.linalg.norm(dirs_body, axis=1, keepdims=True)
    cosines = np.clip(geometry.beam_unit_vectors_body @ unit.T, -1.0, 1.0)  # (geom, bag)
    angles = np.arccos(cosines)
    order = np.argmin(angles, axis=1)
    for i, j in enumerate(order):
        if angles[i, j] > tol_rad:
            raise FileFormatError(
                f"no beam of the bag points within {math.degrees(tol_rad):.3g} deg of beam "
                f"{geometry.beams[i].name!r} (nearest {math.degrees(angles[i, j]):.3g} deg)",
                path=str(src),
            )
    if len(set(order.tolist())) != n_bag:
        raise FileFormatError(
            "two beams of the geometry match the same beam of the bag", path=str(src)
        )
    out: npt.NDArray[np.int64] = order.astype(np.int64)
    return out


def fan_widths_from_centres(centres_rad: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Widths that make beams at sorted ``centres_rad`` tile their fan edge to edge.

    Neighbours must touch, ``w_i + w_{i+1} = 2 (c_{i+1} - c_i)``, which fixes the widths
    up to one free value; it is chosen by least squares to bring each width closest to the
    local spacing (mean of the gaps on either side; the one gap at an end). Equal spacing
    gives equal widths; a single beam gets no width (``NaN``).

    Examples
    --------
    >>> fan_widths_from_centres(np.radians([-20.0, 0.0, 20.0])).round(6).tolist() == (
    ...     np.radians([20.0, 20.0, 20.0]).round(6).tolist())
    True
    """
    c = np.asarray(centres_rad, dtype=np.float64)
    n = c.shape[0]
    if n == 1:
        return np.array([math.nan])
    gaps = np.diff(c)
    local = np.empty(n)
    local[0], local[-1] = gaps[0], gaps[-1]
    local[1:-1] = 0.5 * (gaps[:-1] + gaps[1:])
    # w_i = a_i + s_i * w_0 with s_i = (-1)^i
    a = np.zeros(n)
    s = np.ones(n)
    for i in range(1, n):
        a[i] = 2.0 * gaps[i - 1] - a[i - 1]
        s[i] = -s[i - 1]
    w0 = float(np.sum(s * (local - a)) / n)
    return a + s * w0


def _names(prefix: str, angles: npt.NDArray[np.float64], centre: int | None) -> list[str]:
    order = np.argsort(angles)
    if centre is not None:
        pos = int(np.where(order == centre)[0][0])
        return [f"{prefix}{int(np.where(order == i)[0][0]) - pos:+d}" for i in range(len(angles))]
    digits = max(3, len(str(len(angles) - 1)))
    return [f"{prefix}{int(np.where(order == i)[0][0]):0{digits}d}" for i in range(len(angles))]


@dataclass(frozen=True)
class _FanMembership:
    """Which beams of a bag lie in the horizontal (H) and vertical (V) fans."""

    #: Per beam: in the horizontal plane (elevation 0), in the vertical plane (azimuth 0).
    in_h: npt.NDArray[np.bool_]
    in_v: npt.NDArray[np.bool_]
    #: Whether there is an H fan (always, unless every beam is in the V fan only), a V fan.
    has_h: bool
    has_v: bool
    #: The beam on both axes (the centre of a cross), if any.
    centre: int | None

    @property
    def h_idx(self) -> npt.NDArray[np.intp]:
        return np.where(self.in_h if self.has_h else np.zeros_like(self.in_h))[0]

    @property
    def v_idx(self) -> npt.NDArray[np.intp]:
        return np.where(self.in_v if self.has_v else np.zeros_like(self.in_v))[0]

    def of_beam(self, i: int) -> tuple[Literal["H", "V"], ...]:
        """The fans of beam ``i``: both for the centre of a cross, else its own."""
        if i == self.centre and self.has_v and self.has_h:
            return ("H", "V")
        return ("H",) if self.in_h[i] and self.has_h else ("V",)


def _fan_membership(
    az: npt.NDArray[np.float64], el: npt.NDArray[np.float64], src: Path
) -> _FanMembership:
    """Fans of the beams at azimuths ``az`` and elevations ``el`` (rad).

    Raises
    ------
    FileFormatError
        A beam in neither plane.
    """
    in_h = np.abs(el) <= PLANE_TOL_RAD
    in_v = np.abs(az) <= PLANE_TOL_RAD
    neither = np.where(~in_h & ~in_v)[0]
    if neither.size:
        raise FileFormatError(
            f"beam {int(neither[0])} (azimuth {math.degrees(az[neither[0]]):.3g} deg, elevation "
            f"{math.degrees(el[neither[0]]):.3g} deg) lies in neither the horizontal nor the "
            "vertical plane; pass geometry= to import_bag",
            path=str(src),
        )
    has_v = bool((in_v & ~in_h).any())
    has_h = bool((in_h & ~in_v).any()) or not has_v
    both = np.where(in_h & in_v)[0]
    return _FanMembership(in_h, in_v, has_h, has_v, int(both[0]) if both.size else None)


def _beam_names(
    az: npt.NDArray[np.float64], el: npt.NDArray[np.float64], fans: _FanMembership
) -> list[str]:
    """``C`` for a centre beam, ``H...`` / ``V...`` for the others (see :func:`_names`)."""
    names = [""] * az.shape[0]
    h_idx, v_idx, centre = fans.h_idx, fans.v_idx, fans.centre
    if h_idx.size:
        h_centre = None if centre is None else int(np.where(h_idx == centre)[0][0])
        for i, nm in zip(h_idx, _names("H", az[h_idx], h_centre), strict=True):
            names[i] = nm
    if v_idx.size:
        v_centre = (
            None if centre is None or not fans.has_v else int(np.where(v_idx == centre)[0][0])
        )
        for i, nm in zip(v_idx, _names("V", el[v_idx], v_centre), strict=True):
            if not names[i]:
                names[i] = nm
    if centre is not None:
        names[centre] = "C"
    return names


def _in_fan_widths(
    angles: npt.NDArray[np.float64], idx: npt.NDArray[np.intp]
) -> npt.NDArray[np.float64]:
    """Widths of the beams ``idx`` of one fan from their ``angles``; NaN for the others."""
    widths = np.full(angles.shape[0], math.nan)
    if idx.size:
        order = idx[np.argsort(angles[idx])]
        widths[order] = fan_widths_from_centres(angles[order])
    return widths


def _beam_widths(
    az: npt.NDArray[np.float64],
    el: npt.NDArray[np.float64],
    fans: _FanMembership,
    rx_widths_rad: npt.NDArray[np.float64] | None,
    tx_widths_rad: npt.NDArray[np.float64] | None,
    src: Path,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Azimuth and elevation widths: in-fan from the centres, across the fan reported or equal.

    Raises
    ------
    FileFormatError
        A single beam without reported widths.
    """
    waz = _in_fan_widths(az, fans.h_idx)
    wel = _in_fan_widths(el, fans.v_idx)
    if rx_widths_rad is not None:
        waz = np.where(np.isnan(waz), rx_widths_rad, waz)
    if tx_widths_rad is not None:
        wel = np.where(np.isnan(wel), tx_widths_rad, wel)
    waz = np.where(np.isnan(waz), wel, waz)
    wel = np.where(np.isnan(wel), waz, wel)
    if np.isnan(waz).any():
        raise FileFormatError(
            "a single beam without reported beam widths; pass geometry=", path=str(src)
        )
    return waz, wel


def geometry_from_directions(
    dirs_body: npt.NDArray[np.float64],
    ranges_m: npt.NDArray[np.float64],
    rx_widths_rad: npt.NDArray[np.float64] | None,
    tx_widths_rad: npt.NDArray[np.float64] | None,
    src: Path,
) -> tuple[SonarGeometry, list[str]]:
    """Build a geometry from beam directions (body frame) and bin centres; also notes.

    Beams in the horizontal plane (elevation within :data:`PLANE_TOL_RAD` of 0) form the H
    fan, beams in the vertical plane (azimuth 0) the V fan; a beam on both axes is the
    centre of a cross. In-fan widths come from :func:`fan_widths_from_centres`; the width
    across the fan from the bag's ``ping_info`` beam widths (rx: azimuth, tx: elevation)
    when present, else the beam's in-fan width. Names: ``C`` and ``H±k`` / ``V±k`` around
    a centre beam, else ``H000``... / ``V000``... in angle order.

    Raises
    ------
    FileFormatError
        A beam in neither plane (a 2-D imaging array), or widths that do not form a valid
        geometry (pass ``geometry=`` to :func:`import_bag` then).
    """
    unit = dirs_body / np.linalg.norm(dirs_body, axis=1, keepdims=True)
    az = np.arctan2(unit[:, 1], unit[:, 0])
    el = np.arcsin(np.clip(-unit[:, 2], -1.0, 1.0))
    fans = _fan_membership(az, el, src)
    names = _beam_names(az, el, fans)
    waz, wel = _beam_widths(az, el, fans, rx_widths_rad, tx_widths_rad, src)
    n_bins, max_range, off = _bins(ranges_m, src)
    n = unit.shape[0]
    notes = [f"geometry built from the bag's beam directions ({n} beams)"]
    if off > 1e-3 * max_range / n_bins:
        notes.append(f"bin centres differ by up to {off:.4g} m from equal bins from 0 m")
    try:
        beams = tuple(
            Beam(
                names[i],
                float(az[i]) if fans.in_h[i] else 0.0,
                float(el[i]) if fans.in_v[i] else 0.0,
                float(waz[i]),
                float(wel[i]),
                fans.of_beam(i),
            )
            for i in range(n)
        )
        return SonarGeometry(beams, n_bins, max_range), notes
    except FewbeamError as exc:
        raise FileFormatError(
            f"cannot build a sonar geometry from the beam directions: {exc}; pass geometry=",
            path=str(src),
        ) from None
