"""Validation helpers shared by the world's value classes (private)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from fewbeam.errors import InputError

FloatArray = npt.NDArray[np.float64]


def finite_float(value: object, name: str, where: str) -> float:
    """``value`` as a float, or an :class:`InputError` naming ``where.name``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InputError(f"{where}: {name} must be a real number, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise InputError(f"{where}: {name} must be finite, got {value!r}")
    return out


def positive_float(value: object, name: str, where: str, *, allow_zero: bool = False) -> float:
    """A finite float that is > 0 (or >= 0 with ``allow_zero``)."""
    out = finite_float(value, name, where)
    if out < 0.0 or (out == 0.0 and not allow_zero):
        relation = ">= 0" if allow_zero else "> 0"
        raise InputError(f"{where}: {name} must be {relation}, got {out:g}")
    return out


def vector3(value: object, name: str, where: str) -> FloatArray:
    """A finite, read-only float64 array of shape ``(3,)``."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(
            f"{where}: {name} must be a numeric array of shape (3,), got {value!r}"
        ) from None
    if arr.shape != (3,):
        raise InputError(f"{where}: {name} must have shape (3,), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{where}: {name} must be finite, got {arr.tolist()}")
    arr.flags.writeable = False
    return arr


def points3(value: npt.ArrayLike, name: str, where: str) -> FloatArray:
    """Finite points of shape ``(..., 3)`` as float64."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{where}: {name} must be an array of 3-vectors") from None
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise InputError(f"{where}: {name} must have shape (..., 3), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{where}: {name} must be finite")
    return arr


def unit_vector3(value: object, name: str, where: str) -> FloatArray:
    """A non-zero 3-vector normalised to unit length (read-only)."""
    v = np.array(vector3(value, name, where))
    norm = float(np.linalg.norm(v))
    if norm < 1e-12:
        raise InputError(f"{where}: {name} must be a non-zero vector, got {v.tolist()}")
    v /= norm
    v.flags.writeable = False
    return v
