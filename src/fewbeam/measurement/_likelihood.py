"""Per-sample log-likelihood ratios ln p(z | H1) / p(z | H0) and the log-odds update.

Exponential intensity (Rayleigh envelope), ``I = 10**(z/10)``, ``r = m1/m0 = 10**(Δ/10)``::

    p(I | m) = exp(-I/m) / m
    LLR(z)   = ln(m0/m1) + I (1/m0 - 1/m1) = -ln r + x (1 - 1/r),     x = I / m0

Log-normal (Gaussian level in dB, standard deviation σ, mean ``mu + b``)::

    LLR(z) = Δ / σ² · (z - mu0 - b - Δ/2)

Saturated sample (censored at ``z_sat``: only ``z >= z_sat`` is known)::

    LLR = ln P(z >= z_sat | H1) - ln P(z >= z_sat | H0)
        = x_sat (1 - 1/r)                                        (exponential)
        = ln Q((z_sat - mu0 - b - Δ)/σ) - ln Q((z_sat - mu0 - b)/σ)  (log-normal, Q = 1 - Φ)

Every LLR is clipped to ``[-max_abs_llr, max_abs_llr]``. The Bayes update of a cell's
occupancy ``p`` by one sample, ``p' = p L1 / (p L1 + (1 - p) L0)``, is in log-odds
``l' = l + LLR``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.special import log_ndtr

from fewbeam.errors import InputError
from fewbeam.measurement._model import MeasurementModel

__all__ = ["MeasurementResult", "log_likelihood_ratio", "posterior_log_odds"]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

_LN10_OVER_10 = math.log(10.0) / 10.0
#: Level differences are clipped to this (dB) before ``10**(d/10)`` so that it cannot
#: overflow; the result is capped by ``max_abs_llr`` long before.
_MAX_DIFF_DB = 3000.0


def _readonly(a: npt.NDArray[np.generic]) -> None:
    a.flags.writeable = False


@dataclass(frozen=True, eq=False)
class MeasurementResult:
    """Log-likelihood ratios of one ping and the status of each sample.

    Every array is shaped ``(n_beams, n_bins)`` and read-only. The masks ``missing``,
    ``out_of_range`` and ``no_background`` are disjoint and their union is ``~valid``;
    ``saturated`` is a subset of ``valid``.

    Parameters
    ----------
    llr
        ``ln p(z | H1) / p(z | H0)`` (nats), clipped to ``±max_abs_llr``; exactly ``0``
        where the sample is not valid.
    valid
        The sample updated its cell (finite, within the model's level bounds, with a
        background); includes the saturated samples.
    missing
        The level was NaN (no sample).
    saturated
        The level was at or above the model's ``saturation_db`` (censored observation).
    out_of_range
        The level was ±inf or outside ``[min_level_db, max_level_db]``.
    no_background
        The level was usable but the background there was NaN (not yet known).
    """

    llr: FloatArray
    valid: BoolArray
    missing: BoolArray
    saturated: BoolArray
    out_of_range: BoolArray
    no_background: BoolArray

    @property
    def n_valid(self) -> int:
        """Number of samples that update their cell."""
        return int(np.count_nonzero(self.valid))

    @property
    def n_missing(self) -> int:
        """Number of NaN samples."""
        return int(np.count_nonzero(self.missing))

    @property
    def n_saturated(self) -> int:
        """Number of saturated (censored) samples."""
        return int(np.count_nonzero(self.saturated))

    @property
    def n_out_of_range(self) -> int:
        """Number of infinite or implausible samples."""
        return int(np.count_nonzero(self.out_of_range))

    @property
    def n_no_background(self) -> int:
        """Number of samples skipped for want of a background level."""
        return int(np.count_nonzero(self.no_background))


def _as_2d(name: str, value: npt.ArrayLike) -> FloatArray:
    if np.iscomplexobj(np.asarray(value)):
        raise InputError(f"{name} must be real, got complex values")
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a numeric array: {exc}") from None
    if arr.ndim != 2 or arr.size == 0:
        raise InputError(f"{name} must be a non-empty 2-D array (n_beams, n_bins), got {arr.shape}")
    return arr


def _sensitivity(
    sensitivity_db: npt.ArrayLike | None, model: MeasurementModel, shape: tuple[int, int]
) -> FloatArray:
    if sensitivity_db is None:
        return np.asarray(model.sensitivity_db, dtype=np.float64)
    try:
        s = np.asarray(sensitivity_db, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"sensitivity_db must be numeric: {exc}") from None
    if not (s.ndim == 0 or s.shape in ((shape[0],), shape)):
        raise InputError(
            f"sensitivity_db must be a scalar, shape (n_beams,) = ({shape[0]},) or "
            f"(n_beams, n_bins) = {shape}, got shape {s.shape}"
        )
    bad = ~np.isfinite(s) | (s < 0.0)
    if np.any(bad):
        where = tuple(int(i) for i in np.argwhere(bad)[0]) if s.ndim else ()
        raise InputError(
            f"sensitivity_db must be finite and >= 0 dB, got {float(s[where])} at index {where}"
        )
    if s.ndim == 1:
        s = s[:, np.newaxis]
    return s


def log_likelihood_ratio(
    level_db: npt.ArrayLike,
    background_db: npt.ArrayLike,
    model: MeasurementModel,
    sensitivity_db: npt.ArrayLike | None = None,
) -> MeasurementResult:
    """Log-likelihood ratio of "occupied" (H1) against "empty" (H0) for each sample.

    Parameters
    ----------
    level_db
        Received levels, shape ``(n_beams, n_bins)`` (dB re 1 µPa, or any reference that
        ``background_db`` shares). NaN marks a missing sample.
    background_db
        H0 level ``mu0`` = 10 log10 of the background's mean intensity, same shape and
        reference as ``level_db``; NaN where unknown (that sample then updates nothing).
    model
        Likelihood family, sensitivity, saturation and bounds.
    sensitivity_db
        Overrides ``model.sensitivity_db`` (dB, >= 0): a scalar, one value per beam
        (shape ``(n_beams,)``) or per sample (``(n_beams, n_bins)``).

    Returns
    -------
    MeasurementResult
        ``llr`` (nats) and the sample masks; see the module docstring for the equations.
        ``Delta = 0`` gives ``llr == 0`` everywhere.

    Raises
    ------
    InputError
        ``level_db`` or ``background_db`` is not a non-empty real 2-D array, their shapes
        differ, ``background_db`` holds ±inf, or ``sensitivity_db`` has another shape or a
        negative or non-finite value.

    Notes
    -----
    Exponential intensity is the fully developed speckle of reverberation and of a target
    made of many scatterers (Rayleigh envelope); the log-normal family is the Gaussian
    approximation of the level in dB. Reference: Morency, Stilwell & Krauss, "Use of a
    low-cost forward-looking sonar for collision avoidance in small AUVs", [Measurement
    Model]; for the statistics of speckle, Abraham, *Underwater Acoustic Signal
    Processing*, Springer 2019 (doi:10.1007/978-3-319-92983-5).

    Examples
    --------
    >>> m = MeasurementModel(sensitivity_db=7.0)
    >>> res = log_likelihood_ratio([[60.0, 70.0, np.nan]], [[60.0, 60.0, 60.0]], m)
    >>> np.round(res.llr, 3)
    array([[-0.811,  6.393,  0.   ]])
    >>> res.n_valid, res.n_missing
    (2, 1)
    """
    z = _as_2d("level_db", level_db)
    mu0 = _as_2d("background_db", background_db)
    if mu0.shape != z.shape:
        raise InputError(
            f"background_db must have the shape of level_db {z.shape}, got {mu0.shape}"
        )
    if np.any(np.isinf(mu0)):
        where = tuple(int(i) for i in np.argwhere(np.isinf(mu0))[0])
        raise InputError(f"background_db must be finite or NaN, got inf at (beam, bin) {where}")
    delta = _sensitivity(sensitivity_db, model, z.shape)

    missing = np.isnan(z)
    in_bounds = (z >= model.min_level_db) & (z <= model.max_level_db)  # False for NaN
    out_of_range = ~(missing | in_bounds)
    no_background = in_bounds & np.isnan(mu0)
    valid = in_bounds & ~no_background
    if model.saturation_db is None:
        saturated = np.zeros(z.shape, dtype=np.bool_)
    else:
        saturated = valid & (z >= model.saturation_db)
    llr = llr_values(
        z, mu0, model, delta, valid, None if model.saturation_db is None else saturated
    )
    for a in (llr, valid, missing, saturated, out_of_range, no_background):
        _readonly(a)
    return MeasurementResult(llr, valid, missing, saturated, out_of_range, no_background)


def llr_values(
    z: FloatArray,
    mu0: FloatArray,
    model: MeasurementModel,
    delta: float | FloatArray,
    valid: BoolArray | None,
    saturated: BoolArray | None,
) -> FloatArray:
    """The LLR of :func:`log_likelihood_ratio` from arguments already checked (a new array).

    ``z`` and ``mu0`` are float arrays of one shape, ``mu0`` without infinities;
    ``delta`` is a scalar or broadcasts to them (dB); ``valid`` marks the samples to
    score (the others get 0), ``None`` when every sample is valid (finite and within the
    model's bounds, with a finite ``mu0``); ``saturated`` marks the valid samples at or
    above ``model.saturation_db`` (``None`` when the model has no saturation). For callers
    that screen their data themselves, every ping.
    """
    z_eff = z if model.saturation_db is None else np.minimum(z, model.saturation_db)
    with np.errstate(invalid="ignore"):  # NaN and inf - inf where the sample is not valid
        d = z_eff - mu0
    np.clip(d, -_MAX_DIFF_DB, _MAX_DIFF_DB, out=d)

    if model.family == "exponential":
        if np.ndim(delta) == 0:
            log_r: float | FloatArray = float(delta) * _LN10_OVER_10
            gain: float | FloatArray = -math.expm1(-float(log_r))  # 1 - 1/r
        else:
            log_r = np.asarray(delta) * _LN10_OVER_10
            gain = -np.expm1(-log_r)
        d *= _LN10_OVER_10
        llr = np.exp(d, out=d)
        llr *= gain
        llr -= log_r if saturated is None else np.where(saturated, 0.0, log_r)
    else:
        sigma = model.lognormal_sigma_db
        u0 = (d - model.lognormal_mean_offset_db) / sigma
        dd = np.broadcast_to(np.asarray(delta) / sigma, z.shape)
        llr = dd * (u0 - 0.5 * dd)
        if saturated is not None and np.any(saturated):
            us, ds = u0[saturated], dd[saturated]
            llr[saturated] = log_ndtr(ds - us) - log_ndtr(-us)
    np.clip(llr, -model.max_abs_llr, model.max_abs_llr, out=llr)
    if valid is None:
        return llr
    out: FloatArray = np.where(valid, llr, 0.0)
    return out


def posterior_log_odds(
    prior_log_odds: npt.ArrayLike,
    llr: npt.ArrayLike,
    *,
    min_log_odds: float = -math.inf,
    max_log_odds: float = math.inf,
) -> FloatArray:
    """Recursive Bayes update of occupancy in log-odds: ``l' = clip(l + LLR)``.

    Equivalent to ``p' = p L1 / (p L1 + (1 - p) L0)`` with ``l = ln(p / (1 - p))`` and
    ``LLR = ln(L1 / L0)``; the clamps keep a cell from becoming certain forever.

    Parameters
    ----------
    prior_log_odds
        Log-odds of occupancy before the measurement (nats), any shape.
    llr
        Log-likelihood ratios, broadcastable to ``prior_log_odds``.
    min_log_odds, max_log_odds
        Clamps of the posterior (nats).

    Returns
    -------
    numpy.ndarray
        Posterior log-odds, the broadcast shape.

    Raises
    ------
    InputError
        ``min_log_odds > max_log_odds``.

    Examples
    --------
    >>> posterior_log_odds([0.0, -2.0], [1.5, -10.0], min_log_odds=-5.0)
    array([ 1.5, -5. ])
    """
    if not min_log_odds <= max_log_odds:
        raise InputError(
            f"min_log_odds ({min_log_odds}) must not exceed max_log_odds ({max_log_odds})"
        )
    out = np.asarray(prior_log_odds, dtype=np.float64) + np.asarray(llr, dtype=np.float64)
    return np.clip(out, min_log_odds, max_log_odds)
