"""What every case of the benchmark shares: the check guarding a figure, the timing summary."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from fewbeam.errors import FewbeamError

__all__ = ["BenchmarkCheckError", "Progress", "check", "stats_us"]

FloatArray = npt.NDArray[np.float64]
Progress = Callable[[str], None]


class BenchmarkCheckError(FewbeamError, RuntimeError):
    """A benchmark's result disagreed with its reference: no figure is reported."""


def check(condition: bool, what: str) -> None:
    """Raise :class:`BenchmarkCheckError` naming ``what`` unless ``condition``.

    Parameters
    ----------
    condition
        The result agrees with its reference.
    what
        What was checked, for the message.

    Raises
    ------
    BenchmarkCheckError
        ``condition`` is false.

    Examples
    --------
    >>> check(1 + 1 == 2, "arithmetic")
    """
    if not condition:
        raise BenchmarkCheckError(f"benchmark check failed: {what}")


def stats_us(samples_s: Sequence[float] | FloatArray) -> dict[str, float]:
    """p50, p99, max, mean and min of durations (given in s) in µs, and their number."""
    us = np.asarray(samples_s, dtype=np.float64) * 1e6
    return {
        "p50": float(np.percentile(us, 50)),
        "p99": float(np.percentile(us, 99)),
        "max": float(us.max()),
        "mean": float(us.mean()),
        "min": float(us.min()),
        "n": int(us.size),
    }
