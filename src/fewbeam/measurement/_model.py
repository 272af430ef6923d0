"""The measurement model's parameters: sensitivity, likelihood family, validity bounds.

Hypotheses for one observed cell (beam ``b``, range bin ``i``) with received level ``z``
(dB re 1 µPa, a power level)::

    H0 (empty):    mean intensity m0 = 10**(mu0 / 10)          (background: reverberation + noise)
    H1 (occupied): mean intensity m1 = m0 * 10**(Delta / 10)   (mu1 = mu0 + Delta dB)

``mu0`` is always the level of the *mean intensity* of the background, 10 log10 E[I | H0],
which is what a sonar-equation model predicts and what
:class:`~fewbeam.measurement.BackgroundEstimator` estimates. ``Delta`` is the sensitivity
(Morency, Stilwell & Krauss: 4 dB high, 7 dB medium, 10 dB low sensitivity).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Literal, get_args

from fewbeam.checks import finite_real
from fewbeam.errors import ConfigError

__all__ = [
    "DEFAULT_MAX_ABS_LLR",
    "LOGNORMAL_MEAN_OFFSET_DB",
    "LOGNORMAL_SIGMA_DB",
    "Attribution",
    "Family",
    "MeasurementModel",
]

Family = Literal["exponential", "lognormal"]
Attribution = Literal["joint", "per_beam"]

#: Standard deviation of ``10 log10 X`` for an exponential variate ``X`` (dB):
#: ``Var[ln X] = π²/6`` for any scale, so ``σ = (10 / ln 10) · π / √6 ≈ 5.57 dB``.
LOGNORMAL_SIGMA_DB: float = 10.0 / math.log(10.0) * math.pi / math.sqrt(6.0)

#: Mean of ``10 log10 X`` relative to ``10 log10 E[X]`` for an exponential variate (dB):
#: ``E[ln X] = ln E[X] - γ`` (γ the Euler–Mascheroni constant), so the offset is
#: ``-10 γ / ln 10 ≈ -2.51 dB``.
LOGNORMAL_MEAN_OFFSET_DB: float = -10.0 * 0.5772156649015329 / math.log(10.0)

#: Default cap on the magnitude of one sample's log-likelihood ratio (nats); see
#: :class:`MeasurementModel`.
DEFAULT_MAX_ABS_LLR: float = 8.0


def _finite(name: str, value: object) -> float:
    return finite_real(
        value,
        name,
        error=ConfigError,
        kinds=(numbers.Real,),
        not_real="must be a real number, got {type}",
    )


@dataclass(frozen=True)
class MeasurementModel:
    """Parameters of the per-cell likelihoods ``p(z | H0)`` and ``p(z | H1)``.

    Parameters
    ----------
    sensitivity_db
        ``Delta`` (dB, >= 0): the mean intensity under H1 is ``Delta`` dB above the
        background. Smaller is more sensitive (paper: 4 high, 7 medium, 10 low). ``0``
        makes every measurement uninformative (zero log-likelihood ratio).
    family
        ``"exponential"`` (default): the intensity ``I = 10**(z/10)`` is exponential with
        mean ``m`` (fully developed speckle: Rayleigh-distributed envelope).
        ``"lognormal"``: the level ``z`` in dB is Gaussian with standard deviation
        ``lognormal_sigma_db`` and mean ``mu + lognormal_mean_offset_db``
        (``mu = mu0`` under H0, ``mu0 + Delta`` under H1).
    lognormal_sigma_db
        σ of the log-normal family (dB, > 0). Default ``(10/ln 10)·π/√6 ≈ 5.57 dB``, the
        standard deviation of the level of an exponential intensity, so that the
        log-normal family matches the Rayleigh-faded level's first two moments.
    lognormal_mean_offset_db
        Mean of the level in dB minus the mean-intensity level ``mu`` in the log-normal
        family (dB). Default ``-10 γ / ln 10 ≈ -2.51 dB``, the value for an exponential
        intensity, so that the same background level ``mu0`` serves both families. Set it
        to ``0`` when ``mu0`` is itself a mean of levels in dB.
    saturation_db
        Level (dB re 1 µPa) at or above which a sample is flagged saturated (the receiver
        or the recorder clipped it), or ``None`` (no saturation). A saturated sample is a
        censored observation: the true level is at least ``saturation_db``, and its
        log-likelihood ratio uses the survival functions.
    max_abs_llr
        Cap on the magnitude of one sample's log-likelihood ratio (nats, > 0). Default 8:
        for the exponential family at ``Delta = 7`` dB the cap is reached about 10.8 dB
        above the background (3.8 dB above the H1 mean), so echoes that H1 explains keep
        their full weight and only samples far stronger than any hypothesis predicts
        (glitches, interference, boat noise bursts) are limited; one such sample changes
        the odds by at most ``e**8 ≈ 3000``, and H0 samples at the expected
        ``-KL ≈ -0.81`` nats per ping bring the cell back within about ten pings (1 s).
    attribution
        How a range bin's levels become evidence for the map's sectors.
        ``"joint"`` (default): all beams' levels in the bin are read together through the
        beams' two-way patterns (amplitude comparison, as in monopulse direction finding),
        so that an echo leaking into the neighbours of the beam that holds it is attributed
        to that beam's sector alone (``docs/theory-measurement.md``). ``"per_beam"``: each
        beam's level is evidence for its own sector only (the paper's model).
    attribution_min_excess_db
        The joint attribution reads a bin whose strongest beam is at least this far above
        its background (dB, >= 0); a weaker echo's leakage (12 dB and more below it in the
        neighbours) is far below their background, and the two models agree there, so
        such bins keep the per-beam evidence.
    min_level_db, max_level_db
        Plausible bounds of a received level (dB). A finite level outside
        ``[min_level_db, max_level_db]`` is invalid (it updates nothing and is flagged
        ``out_of_range``). The defaults ``-150`` and ``300`` admit levels in dB re 1 µPa
        and recorder levels in dBFS, and reject fill values such as ``-999`` or ``1e20``.

    Raises
    ------
    ConfigError
        A value is not a finite real number, ``sensitivity_db < 0``,
        ``lognormal_sigma_db <= 0``, ``max_abs_llr <= 0``, an unknown ``family``,
        ``min_level_db >= max_level_db``, or ``saturation_db`` outside
        ``(min_level_db, max_level_db]``. The error's ``key`` names the field.

    Examples
    --------
    >>> m = MeasurementModel(sensitivity_db=4.0)
    >>> m.family, round(m.lognormal_sigma_db, 2)
    ('exponential', 5.57)
    >>> MeasurementModel(sensitivity_db=-1.0)
    Traceback (most recent call last):
    ...
    fewbeam.errors.ConfigError: sensitivity_db: must be >= 0 dB, got -1.0
    """

    sensitivity_db: float = 7.0
    family: Family = "exponential"
    lognormal_sigma_db: float = LOGNORMAL_SIGMA_DB
    lognormal_mean_offset_db: float = LOGNORMAL_MEAN_OFFSET_DB
    saturation_db: float | None = None
    max_abs_llr: float = DEFAULT_MAX_ABS_LLR
    min_level_db: float = -150.0
    max_level_db: float = 300.0
    attribution: Attribution = "joint"
    attribution_min_excess_db: float = 10.0

    def __post_init__(self) -> None:
        if self.attribution not in ("joint", "per_beam"):
            raise ConfigError(
                f"must be 'joint' or 'per_beam', got {self.attribution!r}", key="attribution"
            )
        for name in (
            "attribution_min_excess_db",
            "sensitivity_db",
            "lognormal_sigma_db",
            "lognormal_mean_offset_db",
            "max_abs_llr",
            "min_level_db",
            "max_level_db",
        ):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        if self.attribution_min_excess_db < 0.0:
            raise ConfigError(
                f"must be >= 0 dB, got {self.attribution_min_excess_db}",
                key="attribution_min_excess_db",
            )
        if self.sensitivity_db < 0.0:
            raise ConfigError(f"must be >= 0 dB, got {self.sensitivity_db}", key="sensitivity_db")
        families = get_args(Family)
        if self.family not in families:
            names = " or ".join(repr(f) for f in families)
            raise ConfigError(f"must be {names}, got {self.family!r}", key="family")
        if self.lognormal_sigma_db <= 0.0:
            raise ConfigError(
                f"must be > 0 dB, got {self.lognormal_sigma_db}", key="lognormal_sigma_db"
            )
        if self.max_abs_llr <= 0.0:
            raise ConfigError(f"must be > 0 nats, got {self.max_abs_llr}", key="max_abs_llr")
        if self.min_level_db >= self.max_level_db:
            raise ConfigError(
                f"must be below max_level_db = {self.max_level_db}, got {self.min_level_db}",
                key="min_level_db",
            )
        if self.saturation_db is not None:
            sat = _finite("saturation_db", self.saturation_db)
            if not self.min_level_db < sat <= self.max_level_db:
                raise ConfigError(
                    f"must lie in (min_level_db, max_level_db] = "
                    f"({self.min_level_db}, {self.max_level_db}], got {sat}",
                    key="saturation_db",
                )
            object.__setattr__(self, "saturation_db", sat)
