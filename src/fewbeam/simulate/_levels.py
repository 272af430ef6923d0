"""Expected received levels, split by cause (private module)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fewbeam.units import db_from_power_ratio

__all__ = ["LevelComponents"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class LevelComponents:
    """Expected (mean) received levels of one ping, by cause, each ``(n_beams, n_bins)``.

    All in dB re 1 µPa (mean intensity over the bin); ``-inf`` where a cause contributes
    nothing (no surface reverberation before the surface is in range, no echo without a
    target). Causes add as powers: ``total = 10 log10 Σ 10^(L/10)``.

    Attributes
    ----------
    echo_db
        Target echoes.
    seafloor_db, surface_db, volume_db
        Reverberation from the bottom, the surface and the water column.
    noise_db
        Ambient, receiver and boat noise (the same in every bin of a beam).
    total_db
        Their power sum.
    """

    echo_db: FloatArray
    seafloor_db: FloatArray
    surface_db: FloatArray
    volume_db: FloatArray
    noise_db: FloatArray
    total_db: FloatArray

    @classmethod
    def from_intensities(
        cls,
        echo: FloatArray,
        seafloor: FloatArray,
        surface: FloatArray,
        volume: FloatArray,
        noise: FloatArray,
    ) -> LevelComponents:
        """Components from mean intensities (µPa²), each ``(n_beams, n_bins)``."""
        total = echo + seafloor + surface + volume + noise
        arrays = [db_from_power_ratio(a) for a in (echo, seafloor, surface, volume, noise, total)]
        for a in arrays:
            a.flags.writeable = False
        return cls(*arrays)

    @property
    def reverberation_db(self) -> FloatArray:
        """Power sum of the seafloor, surface and volume reverberation (dB re 1 µPa)."""
        lin = sum(10.0 ** (a / 10.0) for a in (self.seafloor_db, self.surface_db, self.volume_db))
        return db_from_power_ratio(np.asarray(lin))

    @property
    def background_db(self) -> FloatArray:
        """Power sum of everything but the echoes (the H0 mean level, dB re 1 µPa)."""
        lin = sum(
            10.0 ** (a / 10.0)
            for a in (self.seafloor_db, self.surface_db, self.volume_db, self.noise_db)
        )
        return db_from_power_ratio(np.asarray(lin))
