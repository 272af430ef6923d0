"""Input validation shared by the acoustics functions (private).

Every public acoustics function converts its numeric inputs with :func:`as_float_array`,
which rejects non-numeric and non-finite values and values outside a documented range with
a :class:`fewbeam.errors.InputError` naming the function, the parameter, the offending
value and what was expected.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from fewbeam.errors import InputError

FloatArray = npt.NDArray[np.float64]


def as_float_array(
    value: npt.ArrayLike,
    name: str,
    where: str,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    strict_minimum: bool = False,
    strict_maximum: bool = False,
    unit: str = "",
) -> FloatArray:
    """Return ``value`` as a float64 array after checking it is finite and within range.

    Parameters
    ----------
    value
        Scalar or array-like input.
    name
        Parameter name, used in the message.
    where
        Public function name, used in the message.
    minimum, maximum
        Bounds (``None``: unbounded).
    strict_minimum, strict_maximum
        Whether the bound itself is excluded.
    unit
        Unit appended to the bound in the message.

    Raises
    ------
    InputError
        If the value is not numeric, not finite or out of range.
    """
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{where}: {name} must be a real number or array, got {value!r}") from exc
    if not np.all(np.isfinite(arr)):
        bad = arr[~np.isfinite(arr)].flat[0]
        raise InputError(f"{where}: {name} must be finite, got {bad}")
    suffix = f" {unit}" if unit else ""
    if minimum is not None and arr.size:
        low = float(np.min(arr))
        if low < minimum or (strict_minimum and low == minimum):
            relation = ">" if strict_minimum else ">="
            raise InputError(
                f"{where}: {name} must be {relation} {minimum:g}{suffix}, got {low:g}"
                + (" (the smallest value)" if arr.ndim else "")
            )
    if maximum is not None and arr.size:
        high = float(np.max(arr))
        if high > maximum or (strict_maximum and high == maximum):
            relation = "<" if strict_maximum else "<="
            raise InputError(
                f"{where}: {name} must be {relation} {maximum:g}{suffix}, got {high:g}"
                + (" (the largest value)" if arr.ndim else "")
            )
    return arr


def result(values: npt.ArrayLike) -> FloatArray:
    """Return a float64 array, or a numpy float64 scalar (a ``float``) for 0-d results.

    The public functions are annotated as returning ``NDArray[float64]``; for scalar inputs
    they return a ``numpy.float64``, which has the array attributes used in practice
    (``shape``, ``ndim``, ``item``, arithmetic) and is also a Python ``float``.
    """
    return np.asarray(values, dtype=np.float64)[()]


def as_positive_array(value: npt.ArrayLike, name: str, where: str, *, unit: str = "") -> FloatArray:
    """:func:`as_float_array` for a quantity that must be strictly positive."""
    return as_float_array(value, name, where, minimum=0.0, strict_minimum=True, unit=unit)
