"""Two-way beam patterns of a sonar's beams on arbitrary directions.

Shared by the simulator (which integrates reverberation and echoes through them) and the
measurement model's cross-beam attribution (which reads all beams' levels in one range bin
through them), so that both see the same sonar.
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
from fewbeam.sonar._geometry import SonarGeometry

__all__ = ["BeamPatterns"]

FloatArray = npt.NDArray[np.float64]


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

    def two_way(self, directions_body: FloatArray) -> FloatArray:
        """Two-way intensity pattern ``b(d)²`` of every beam, shape ``(n_beams, m)``."""
        b = self.one_way(directions_body)
        out: FloatArray = b * b
        return out
