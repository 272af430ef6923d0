"""A statistical echo model: faded received levels around an expected level.

Each sample's intensity is the expected (mean) intensity times an independent unit-mean
exponential variate: fully developed speckle, the sum of many scatterers' echoes with
random phases (Rayleigh-distributed envelope). Background reverberation and noise and a
target echo are all drawn this way, so a ping with a target is simply
``draw_levels(background_db + echo_excess_db, rng)`` along the echo's bins (intensities of
independent components add: ``10 log10(10**(b/10) + 10**(e/10))``).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from fewbeam.errors import InputError
from fewbeam.measurement._model import LOGNORMAL_MEAN_OFFSET_DB, LOGNORMAL_SIGMA_DB, Family

__all__ = ["draw_levels"]


def draw_levels(
    expected_level_db: npt.ArrayLike,
    rng: np.random.Generator,
    family: Family = "exponential",
    *,
    lognormal_sigma_db: float = LOGNORMAL_SIGMA_DB,
    lognormal_mean_offset_db: float = LOGNORMAL_MEAN_OFFSET_DB,
) -> npt.NDArray[np.float64]:
    """Draw faded levels whose mean intensity is ``expected_level_db``.

    Parameters
    ----------
    expected_level_db
        Level of the mean intensity, 10 log10 E[I] (dB, any reference), any shape.
    rng
        The random generator (the only source of randomness).
    family
        ``"exponential"``: ``I = E[I] · X`` with ``X ~ Exp(1)`` (Rayleigh envelope).
        ``"lognormal"``: level ``~ N(expected + lognormal_mean_offset_db,
        lognormal_sigma_db²)``; the defaults match the first two moments of the
        exponential's level in dB.
    lognormal_sigma_db, lognormal_mean_offset_db
        Parameters of the log-normal family (dB).

    Returns
    -------
    numpy.ndarray
        Levels (dB, same reference), the shape of ``expected_level_db``. NaN in gives NaN
        out.

    Raises
    ------
    InputError
        ``rng`` is not a ``numpy.random.Generator``, ``family`` is unknown, or
        ``lognormal_sigma_db`` is not a finite positive number.

    Examples
    --------
    >>> z = draw_levels(np.full(100_000, 60.0), np.random.default_rng(0))
    >>> round(float(10 * np.log10(np.mean(10 ** (z / 10)))), 1)
    60.0
    >>> round(float(np.std(z)), 1)
    5.6
    """
    if not isinstance(rng, np.random.Generator):
        raise InputError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    mean_db = np.asarray(expected_level_db, dtype=np.float64)
    if family == "exponential":
        x = np.maximum(rng.standard_exponential(mean_db.shape), np.finfo(np.float64).tiny)
        return np.asarray(mean_db + 10.0 * np.log10(x), dtype=np.float64)
    if family == "lognormal":
        if not (np.isfinite(lognormal_sigma_db) and lognormal_sigma_db > 0.0):
            raise InputError(f"lognormal_sigma_db must be finite and > 0, got {lognormal_sigma_db}")
        noise = rng.standard_normal(mean_db.shape) * lognormal_sigma_db
        return np.asarray(mean_db + lognormal_mean_offset_db + noise, dtype=np.float64)
    raise InputError(f"family must be 'exponential' or 'lognormal', got {family!r}")
