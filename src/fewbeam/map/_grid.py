"""The vehicle-relative polar grid whose cells are the beams' footprints.

Cell ``(j, k, i)`` is azimuth sector ``j`` (port to starboard), elevation sector ``k``
(down to up) and range bin ``i`` (near to far, 0-based): the region
``az[j] < azimuth <= az[j+1]``, ``el[k] < elevation <= el[k+1]``,
``r[i] < range <= r[i+1]``. Arrays over cells are shaped ``(n_az, n_el, n_r)``.

Its volume (elevation measured from the horizontal, so the volume element is
``r² cos(el) dr daz del``; the paper's ``r² sin φ`` with φ the polar angle) is::

    V = (r[i+1]³ - r[i]³) / 3 · (az[j+1] - az[j]) · (sin el[k+1] - sin el[k])

The prototype's 3-D grid is 5 x 5 x 219; only the nine beam-footprint sectors (the
horizontal row and vertical column through the centre) are observed, the corner sectors
change only through propagation. The 2 x 2-D approximation is two grids: a horizontal one
(all azimuth sectors, the centre elevation sector) and a vertical one (the centre azimuth
sector, all elevation sectors); the centre beam feeds both.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np
import numpy.typing as npt

from fewbeam.errors import GeometryError
from fewbeam.sonar import SonarGeometry

__all__ = ["GridKind", "PolarGrid"]

GridKind = Literal["3d", "horizontal", "vertical"]


def _frozen(a: npt.ArrayLike, dtype: type = np.float64) -> npt.NDArray[np.float64]:
    out: npt.NDArray[np.float64] = np.array(a, dtype=dtype, copy=True)
    out.flags.writeable = False
    return out


@dataclass(frozen=True, eq=False)
class PolarGrid:
    """Edges of a vehicle-relative polar grid and which beam observes each sector.

    Parameters
    ----------
    range_edges_m
        Increasing range edges starting at 0, shape ``(n_r + 1,)`` (m).
    azimuth_edges_rad
        Increasing azimuth sector edges, shape ``(n_az + 1,)``; positive to starboard.
    elevation_edges_rad
        Increasing elevation sector edges, shape ``(n_el + 1,)``; positive up.
    sector_beam
        Ping row that observes each sector, shape ``(n_az, n_el)``; ``-1`` where no beam
        does.
    kind
        ``"3d"``, ``"horizontal"`` or ``"vertical"``.

    Examples
    --------
    >>> g = PolarGrid.from_geometry(SonarGeometry.paper_9beam())
    >>> g.shape, int(g.observed.sum())
    ((5, 5, 219), 9)
    >>> h, v = PolarGrid.pair_from_geometry(SonarGeometry.paper_9beam())
    >>> h.shape, v.shape
    ((5, 1, 219), (1, 5, 219))
    """

    range_edges_m: npt.NDArray[np.float64]
    azimuth_edges_rad: npt.NDArray[np.float64]
    elevation_edges_rad: npt.NDArray[np.float64]
    sector_beam: npt.NDArray[np.int64]
    kind: GridKind = "3d"

    def __post_init__(self) -> None:
        for name in ("range_edges_m", "azimuth_edges_rad", "elevation_edges_rad"):
            a = _frozen(getattr(self, name))
            if a.ndim != 1 or a.size < 2 or not np.all(np.isfinite(a)) or np.any(np.diff(a) <= 0):
                raise GeometryError(f"{name} must be a finite increasing 1-D array of >= 2 edges")
            object.__setattr__(self, name, a)
        if self.range_edges_m[0] != 0.0:
            raise GeometryError("range_edges_m must start at 0")
        if self.elevation_edges_rad[0] <= -np.pi / 2 or self.elevation_edges_rad[-1] >= np.pi / 2:
            raise GeometryError("elevation_edges_rad must lie strictly within +-90 deg")
        sb = np.array(self.sector_beam, dtype=np.int64, copy=True)
        if sb.shape != (self.n_az, self.n_el):
            raise GeometryError(
                f"sector_beam must have shape (n_az, n_el) = {(self.n_az, self.n_el)}, "
                f"got {sb.shape}"
            )
        sb.flags.writeable = False
        object.__setattr__(self, "sector_beam", sb)

    # ---------------------------------------------------------- constructors
    @classmethod
    def from_geometry(cls, geometry: SonarGeometry) -> PolarGrid:
        """The full 3-D grid of a sonar layout (every sector of both fans' product)."""
        n_az = len(geometry.azimuth_edges_rad) - 1
        n_el = len(geometry.elevation_edges_rad) - 1
        sb = np.full((n_az, n_el), -1, dtype=np.int64)
        for row, (j, k) in enumerate(geometry.beam_sectors):
            sb[j, k] = row
        return cls(
            geometry.range_edges_m,
            geometry.azimuth_edges_rad,
            geometry.elevation_edges_rad,
            sb,
            "3d",
        )

    @classmethod
    def pair_from_geometry(cls, geometry: SonarGeometry) -> tuple[PolarGrid, PolarGrid]:
        """The 2 x 2-D approximation: ``(horizontal, vertical)`` grids sharing the centre beam.

        The horizontal grid spans all azimuth sectors and the elevation sector through zero;
        the vertical grid the azimuth sector through zero and all elevation sectors. A
        layout without a vertical fan has a vertical grid of one sector (its centre beam).
        """
        full = cls.from_geometry(geometry)
        az, el = geometry.azimuth_edges_rad, geometry.elevation_edges_rad
        j0 = int(np.searchsorted(az, 0.0, side="right") - 1) if len(az) > 2 else 0
        k0 = int(np.searchsorted(el, 0.0, side="right") - 1) if len(el) > 2 else 0
        horizontal = cls(
            geometry.range_edges_m,
            az,
            el[k0 : k0 + 2],
            full.sector_beam[:, k0 : k0 + 1],
            "horizontal",
        )
        vertical = cls(
            geometry.range_edges_m,
            az[j0 : j0 + 2],
            el,
            full.sector_beam[j0 : j0 + 1, :],
            "vertical",
        )
        return horizontal, vertical

    # ---------------------------------------------------------------- shapes
    @property
    def n_r(self) -> int:
        """Number of range bins."""
        return len(self.range_edges_m) - 1

    @property
    def n_az(self) -> int:
        """Number of azimuth sectors."""
        return len(self.azimuth_edges_rad) - 1

    @property
    def n_el(self) -> int:
        """Number of elevation sectors."""
        return len(self.elevation_edges_rad) - 1

    @property
    def shape(self) -> tuple[int, int, int]:
        """``(n_az, n_el, n_r)``."""
        return (self.n_az, self.n_el, self.n_r)

    @property
    def n_cells(self) -> int:
        """Number of cells."""
        return self.n_az * self.n_el * self.n_r

    @cached_property
    def observed(self) -> npt.NDArray[np.bool_]:
        """Sectors that a beam observes, shape ``(n_az, n_el)``."""
        out = self.sector_beam >= 0
        out.flags.writeable = False
        return out

    @cached_property
    def observed_beams(self) -> npt.NDArray[np.int64]:
        """Ping rows that feed this grid, in the flattened order of ``observed`` sectors."""
        out = self.sector_beam[self.observed]
        out.flags.writeable = False
        return out

    # -------------------------------------------------------------- geometry
    @cached_property
    def cell_volume_m3(self) -> npt.NDArray[np.float64]:
        """Cell volumes, shape ``(n_az, n_el, n_r)`` (m³)."""
        r = self.range_edges_m
        dr3 = np.diff(r**3) / 3.0
        daz = np.diff(self.azimuth_edges_rad)
        dsin = np.diff(np.sin(self.elevation_edges_rad))
        out = daz[:, None, None] * dsin[None, :, None] * dr3[None, None, :]
        out.flags.writeable = False
        return out

    @cached_property
    def range_centres_m(self) -> npt.NDArray[np.float64]:
        """Bin centres, shape ``(n_r,)`` (m)."""
        r = self.range_edges_m
        out = 0.5 * (r[:-1] + r[1:])
        out.flags.writeable = False
        return out

    @cached_property
    def azimuth_centres_rad(self) -> npt.NDArray[np.float64]:
        """Sector centre azimuths, shape ``(n_az,)``."""
        a = self.azimuth_edges_rad
        out = 0.5 * (a[:-1] + a[1:])
        out.flags.writeable = False
        return out

    @cached_property
    def elevation_centres_rad(self) -> npt.NDArray[np.float64]:
        """Sector centre elevations, shape ``(n_el,)``."""
        e = self.elevation_edges_rad
        out = 0.5 * (e[:-1] + e[1:])
        out.flags.writeable = False
        return out

    def locate(
        self,
        range_m: npt.ArrayLike,
        azimuth_rad: npt.ArrayLike,
        elevation_rad: npt.ArrayLike,
    ) -> npt.NDArray[np.int64]:
        """Flat cell index of each point, ``-1`` for points outside the grid.

        Cells are half-open on the low side, ``(lo, hi]``, as in the paper. Inputs
        broadcast; the result has their broadcast shape. The flat index is
        ``(j * n_el + k) * n_r + i``, i.e. C order over ``(n_az, n_el, n_r)``.
        """
        r, a, e = np.broadcast_arrays(
            np.asarray(range_m, dtype=np.float64),
            np.asarray(azimuth_rad, dtype=np.float64),
            np.asarray(elevation_rad, dtype=np.float64),
        )
        i = np.searchsorted(self.range_edges_m, r, side="left") - 1
        j = np.searchsorted(self.azimuth_edges_rad, a, side="left") - 1
        k = np.searchsorted(self.elevation_edges_rad, e, side="left") - 1
        inside = (i >= 0) & (i < self.n_r) & (j >= 0) & (j < self.n_az) & (k >= 0) & (k < self.n_el)
        flat = (j * self.n_el + k) * self.n_r + i
        return np.where(inside, flat, -1).astype(np.int64)

    def cell_centres_body(self) -> npt.NDArray[np.float64]:
        """Cell centres in the body frame (x fwd, y stbd, z down), ``(n_az, n_el, n_r, 3)``."""
        a = self.azimuth_centres_rad[:, None, None]
        e = self.elevation_centres_rad[None, :, None]
        r = self.range_centres_m[None, None, :]
        x = r * np.cos(e) * np.cos(a)
        y = r * np.cos(e) * np.sin(a)
        z = -r * np.sin(e) * np.ones_like(a)
        return np.stack(np.broadcast_arrays(x, y, z), axis=-1)
