"""Unit conversions with the units in their names.

Levels in dB are power (intensity) levels unless the name says amplitude: ``10 log10``.

>>> round(float(db_from_power_ratio(100.0)), 6)
20.0
>>> round(float(power_ratio_from_db(3.0)), 4)
1.9953
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = [
    "amplitude_ratio_from_db",
    "db_from_amplitude_ratio",
    "db_from_power_ratio",
    "deg_from_rad",
    "power_ratio_from_db",
    "rad_from_deg",
]

ArrayLike = npt.ArrayLike


def power_ratio_from_db(level_db: ArrayLike) -> npt.NDArray[np.float64]:
    """Linear power (intensity) ratio ``10**(L/10)`` from a level in dB."""
    return np.power(10.0, np.asarray(level_db, dtype=np.float64) / 10.0)


def db_from_power_ratio(ratio: ArrayLike) -> npt.NDArray[np.float64]:
    """Level in dB ``10 log10(ratio)`` from a linear power ratio (0 gives -inf)."""
    with np.errstate(divide="ignore"):
        return 10.0 * np.log10(np.asarray(ratio, dtype=np.float64))


def amplitude_ratio_from_db(level_db: ArrayLike) -> npt.NDArray[np.float64]:
    """Linear amplitude (pressure) ratio ``10**(L/20)`` from a level in dB."""
    return np.power(10.0, np.asarray(level_db, dtype=np.float64) / 20.0)


def db_from_amplitude_ratio(ratio: ArrayLike) -> npt.NDArray[np.float64]:
    """Level in dB ``20 log10(ratio)`` from a linear amplitude ratio (0 gives -inf)."""
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(np.asarray(ratio, dtype=np.float64))


def rad_from_deg(angle_deg: ArrayLike) -> npt.NDArray[np.float64]:
    """Radians from degrees."""
    return np.deg2rad(np.asarray(angle_deg, dtype=np.float64))


def deg_from_rad(angle_rad: ArrayLike) -> npt.NDArray[np.float64]:
    """Degrees from radians."""
    return np.rad2deg(np.asarray(angle_rad, dtype=np.float64))
