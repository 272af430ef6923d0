"""The onboard avoider: one call per ping, propagate → update → choose.

:class:`Avoider` owns the polar map, the background estimator, the motion propagators and
the decision maker, and is the only thing the simulator, replay and campaigns call per
ping. Its :meth:`Avoider.step` never raises on bad sensor data: every fault is handled as
documented in ``docs/robustness.md`` and reported in :attr:`Decision.health`.

Safe fallback, in one sentence: when a ping cannot be used the map is still carried
forward with the (widened) motion model and the decision is made on it, so an obstacle
already seen is still avoided; stale certainty ages toward the prior, never toward "free".
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Literal

import numpy as np
import numpy.typing as npt

from fewbeam.checks import (
    FINITE_NUMBER,
    PYTHON_REAL,
    integer,
    is_finite_real,
    positive,
    probability,
)
from fewbeam.decision import DecisionConfig, DecisionMaker, DecisionResult, HelmPlan
from fewbeam.errors import ConfigError
from fewbeam.health import Health, HealthFlag
from fewbeam.map import PolarMap
from fewbeam.measurement import (
    AdaptiveSensitivity,
    BackgroundEstimator,
    CrossBeamAttribution,
    MeasurementModel,
    dilated_background_db,
    llr_values,
)
from fewbeam.motion import (
    MotionConfig,
    MotionDistribution,
    Propagator,
    motion_distribution_from_nav,
)
from fewbeam.navigation import NavState
from fewbeam.settings import nest_keys, replace_fields, settings_from_json, settings_json
from fewbeam.sonar import Ping, SonarGeometry

__all__ = [
    "PAPER_METHOD",
    "Avoider",
    "AvoiderConfig",
    "Decision",
    "Health",
    "HealthFlag",
    "Waypoint",
]

FloatArray = npt.NDArray[np.float64]
#: Samples with a log-likelihood ratio above this (nats) are not learnt as background.
_EXCLUDE_LLR = 5.0
#: Under H0 the median of a Rayleigh-faded level (an exponential power) sits this far
#: below its mean (dB): -10 log10 ln 2 = 1.5917 dB, used rounded (``docs/replay.md``).
_FADED_MEDIAN_BELOW_MEAN_DB = 1.59
#: A beam-ping's broadband raise is significant beyond this / sqrt(n) dB, n its levels
#: over range: 2.5 standard errors of the median of n faded levels, 2.5 x 6.26 dB. The
#: median of n samples of density f has the standard error 1 / (2 f(median) sqrt(n)); for
#: 10 log10 of an exponential power f(median) = ln 2 ln 10 / 20 per dB, whence
#: 10 / (ln 2 ln 10) = 6.27 dB, used as 6.26 dB (``docs/replay.md``).
_NOISE_RAISE_SIGNIFICANT_DB = 15.65
#: The decision uses the last navigation speed for this long (s) after the navigation
#: stops giving one, then ``nominal_speed_mps``.
_SPEED_MEMORY_S = 5.0
#: A navigation speed below this (m/s) is implausible (a slow reverse is not).
_LOWEST_PLAUSIBLE_SPEED_MPS = -0.5
#: A beam whose levels over range span no more than this (dB) is stuck in that ping.
_STUCK_SPAN_DB = 1e-9
#: The helm's line-of-sight look-ahead (m) when the waypoint gives none.
_DEFAULT_LOOKAHEAD_M = 10.0
#: The cross-track of the helm's plan is capped at this many look-aheads.
_CROSS_TRACK_CAP_LOOKAHEADS = 4.0
#: The adaptive sensitivity's warm-up Δ must be positive: a smaller configured Δ (dB) is
#: raised to this.
_ADAPTIVE_MIN_DEFAULT_DB = 1e-3
Representation = Literal["2x2d", "3d"]
BackgroundSource = Literal["estimated", "model"]

#: The paper's method as dotted :class:`AvoiderConfig` changes: per-beam evidence, ``a⁰`` =
#: hold the heading, a memoryless choice and none of the avoidance additions of issue 12
#: (side commitment, hold, distance horizon, saturation rule, boat-noise rejection). The
#: blanking range is left as it is: it belongs to the sonar (its transmit and ring-down),
#: not to the method; :meth:`AvoiderConfig.paper` also removes it.
PAPER_METHOD: Mapping[str, object] = MappingProxyType(
    {
        "measurement.attribution": "per_beam",
        "decision.a0": "hold_heading",
        "decision.commit_side": False,
        "decision.hold_min_decisions": 0,
        "decision.release_factor": 1.0,
        "decision.horizon_min_m": 0.0,
        "decision.saturation_probability": 1.0,
        "boat_noise_rejection": False,
    }
)


@dataclass(frozen=True)
class Waypoint:
    """Direction from the vehicle to its waypoint in the world frame.

    Parameters
    ----------
    heading_rad
        Heading of the line to the waypoint, clockwise from north.
    pitch_rad
        Elevation of the line to the waypoint, positive up (0 for a waypoint at the
        vehicle's depth).
    track_heading_rad
        Heading of the mission line the helm's guidance follows (clockwise from north),
        or ``None`` when the helm steers straight at the waypoint.
    cross_track_m
        Signed distance of the vehicle from that line (m, positive to starboard of it).
    lookahead_m
        Look-ahead distance of the helm's line-of-sight guidance (m), ``None`` for the
        avoider's default (10 m).
    depth_error_m
        Depth of the mission line minus the vehicle's depth (m, positive: the helm will
        dive), ``None`` when unknown.

    With the track (``track_heading_rad``) the avoider scores ``a⁰`` as the helm's own way
    back to its line (``DecisionConfig.a0 = "helm_plan"``); without it, as the turn
    towards ``heading_rad``.
    """

    heading_rad: float
    pitch_rad: float = 0.0
    track_heading_rad: float | None = None
    cross_track_m: float = 0.0
    lookahead_m: float | None = None
    depth_error_m: float | None = None


_RATE = "must be a probability in (0, 0.5), got {value!r}"


def _positive(name: str, value: object, *, allow_zero: bool = False) -> None:
    positive(
        value,
        name,
        allow_zero=allow_zero,
        error=ConfigError,
        kinds=PYTHON_REAL,
        message=FINITE_NUMBER,
    )


@dataclass(frozen=True)
class AvoiderConfig:
    """Settings of the onboard avoider (the paper's parameters live in the parts).

    Parameters
    ----------
    representation
        ``"2x2d"`` (horizontal + vertical maps, the paper's practical choice) or ``"3d"``.
    measurement
        Likelihood family and the sensitivity Δ (``measurement.sensitivity_db``).
    motion
        Velocity-distribution defaults, cache and combination rule of the propagation.
    decision
        Actions, horizon, trajectories, vehicle radius, c_d, c, C1, risk tolerance.
    prior, p_min, p_max
        Occupancy prior of a cell never observed, and the clamps of every cell.
    background
        ``"estimated"`` (from the data; works on a sonar nobody calibrated) or ``"model"``
        (``step`` is given ``background_db`` from the sonar model).
    background_time_constant_s, background_min_pings
        Forgetting time and warm-up of the background estimator.
    nav_max_age_s
        Navigation older than this is stale: wide motion distributions are used.
    max_speed_mps, max_rate_rps
        Plausibility limits of navigation; beyond them it is ignored.
    nominal_speed_mps
        Speed assumed for the decision when navigation gives none.
    gap_reset_s
        A gap between pings longer than this resets the map to the prior.
    aging_time_constant_s
        During a gap of more than ``gap_pings`` ping intervals, the map's log-odds relax
        toward the prior with this time constant.
    gap_pings
        Intervals between pings beyond which a gap is flagged and the map ages.
    dead_beam_pings
        A beam that is all missing or constant for this many consecutive pings is dead.
    boat_noise_rejection
        Leave out a beam-ping whose median level over range is raised by more than
        ``noise_rejection_db`` above the background (broadband noise, not an echo, which
        sits at a few ranges and does not move the median); a smaller but significant
        raise (beyond 2.5 standard errors of the median) is subtracted from that
        beam-ping, so that it adds no evidence while an echo still stands out. On by
        default: boat noise was the field trial's main source of false alarms (on the
        ``claytor`` replay at 7 dB it removes every false takeover, 0.44 → 0 s per minute,
        with the same first detection; ``docs/replay.md``); off in :meth:`paper`.
    noise_rejection_db
        Threshold of the boat-noise test (dB).
    adaptive_sensitivity
        Derive Δ per beam from the recent background statistics to hold
        ``adaptive_target_rate`` (:class:`~fewbeam.measurement.AdaptiveSensitivity`);
        ``measurement.sensitivity_db`` is then only the value used during warm-up.
    adaptive_target_rate
        Per-sample probability that ten background pings of a cell push it toward
        "occupied" (``docs/replay.md``), in (0, 0.5); 5e-3 gives Δ ≈ 7 dB on Rayleigh
        background.
    blind_after_s
        No usable ping for this long sets the ``BLIND`` health flag.
    background_dilation_bins
        Next to a step of more than 3 dB in range, the estimated background the
        likelihood reads is the largest estimate within this many bins
        (:func:`~fewbeam.measurement.dilated_background_db`; 0: off). The boundaries'
        returns rise by 10 dB and more within a bin where a beam's sidelobe meets the surface or the
        bottom at normal incidence, and the vehicle's depth jitter of a few centimetres
        moves that step by a bin from ping to ping; the estimate, a median over seconds,
        sits between the two levels, and the bins at the step would read the lit ping as
        an echo 4 to 10 dB above the background, ping after ping. Default 1.

    Raises
    ------
    ConfigError
        A value out of range; the error's ``key`` names it.
    """

    representation: Representation = "2x2d"
    measurement: MeasurementModel = field(default_factory=MeasurementModel)
    motion: MotionConfig = field(default_factory=MotionConfig)
    decision: DecisionConfig = field(default_factory=DecisionConfig)
    prior: float = 1e-6
    p_min: float = 1e-7
    p_max: float = 0.999
    background: BackgroundSource = "estimated"
    background_time_constant_s: float = 5.0
    background_min_pings: int = 20
    nav_max_age_s: float = 0.5
    max_speed_mps: float = 4.0
    max_rate_rps: float = 1.0
    nominal_speed_mps: float = 1.5
    gap_reset_s: float = 2.0
    aging_time_constant_s: float = 5.0
    gap_pings: float = 3.0
    dead_beam_pings: int = 20
    boat_noise_rejection: bool = True
    noise_rejection_db: float = 3.0
    blind_after_s: float = 1.0
    adaptive_sensitivity: bool = False
    adaptive_target_rate: float = 5e-3
    background_dilation_bins: int = 1

    def __post_init__(self) -> None:
        if self.representation not in ("2x2d", "3d"):
            raise ConfigError(
                f"must be '2x2d' or '3d', got {self.representation!r}", key="representation"
            )
        if self.background not in ("estimated", "model"):
            raise ConfigError(
                f"must be 'estimated' or 'model', got {self.background!r}", key="background"
            )
        for name, cls in (
            ("measurement", MeasurementModel),
            ("motion", MotionConfig),
            ("decision", DecisionConfig),
        ):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(f"must be a {cls.__name__}", key=name)
        for name in ("prior", "p_min", "p_max"):
            inside = "must be a probability in (0, 1), got {value!r}"
            v = getattr(self, name)
            probability(v, name, error=ConfigError, kinds=PYTHON_REAL, message=inside)
        if not self.p_min <= self.prior <= self.p_max:
            raise ConfigError(
                f"must lie in [p_min, p_max] = [{self.p_min}, {self.p_max}], got {self.prior}",
                key="prior",
            )
        for name in (
            "background_time_constant_s",
            "nav_max_age_s",
            "max_speed_mps",
            "max_rate_rps",
            "gap_reset_s",
            "aging_time_constant_s",
            "gap_pings",
            "noise_rejection_db",
            "blind_after_s",
        ):
            _positive(name, getattr(self, name))
        _positive("nominal_speed_mps", self.nominal_speed_mps, allow_zero=True)
        for name in ("background_min_pings", "dead_beam_pings"):
            integer(getattr(self, name), name, low=1, error=ConfigError)
        integer(self.background_dilation_bins, "background_dilation_bins", low=0, error=ConfigError)
        if not isinstance(self.boat_noise_rejection, bool):
            raise ConfigError("must be true or false", key="boat_noise_rejection")
        if not isinstance(self.adaptive_sensitivity, bool):
            raise ConfigError("must be true or false", key="adaptive_sensitivity")
        rate = self.adaptive_target_rate
        name = "adaptive_target_rate"
        probability(rate, name, upper=0.5, error=ConfigError, kinds=PYTHON_REAL, message=_RATE)

    @classmethod
    def paper(cls, **changes: object) -> AvoiderConfig:
        """The paper's avoider: per-beam evidence, ``a⁰`` = hold heading, memoryless choice.

        Per-beam evidence (``measurement.attribution = "per_beam"``), ``a⁰`` = hold the
        heading (``decision.a0 = "hold_heading"``), no side commitment, no hold and the
        release at the takeover tolerance (``hold_min_decisions = 0``,
        ``release_factor = 1``), a horizon in time only (``horizon_min_m = 0``), no
        blanking range and no boat-noise rejection: fewbeam's behaviour before the
        avoidance work of issue 12 (:data:`PAPER_METHOD` and ``decision.blanking_m = 0``).

        Keyword arguments are dotted changes as for :meth:`replace`.

        >>> cfg = AvoiderConfig.paper()
        >>> cfg.measurement.attribution, cfg.decision.a0, cfg.decision.commit_side
        ('per_beam', 'hold_heading', False)
        """
        paper = {**PAPER_METHOD, "decision.blanking_m": 0.0, **changes}
        return cls().replace(**paper)

    @property
    def interval_quantum_s(self) -> float:
        """The step (s) the map's propagation interval is rounded to (the rest carried on).

        One lattice step of displacement at the highest plausible speed:
        ``motion.displacement_step_m / max_speed_mps`` (2.5 ms by default).

        >>> AvoiderConfig().interval_quantum_s
        0.0025
        """
        return self.motion.displacement_step_m / self.max_speed_mps

    def replace(self, **changes: object) -> AvoiderConfig:
        """A copy with some fields changed; dotted names reach into the parts, at any depth.

        >>> cfg = AvoiderConfig().replace(**{"measurement.sensitivity_db": 4.0})
        >>> cfg.measurement.sensitivity_db
        4.0

        Raises
        ------
        ConfigError
            An unknown field name (the error's ``key`` names it), or a value a part
            rejects (``key`` is the field's dotted name, ``decision.c_d``).
        """
        return replace_fields(self, nest_keys(changes))

    def to_json(self) -> str:
        """The settings as JSON text, the run logs' ``settings_json`` (keys sorted).

        :meth:`from_json` reads it back (:func:`fewbeam.settings.settings_json`).

        >>> AvoiderConfig().to_json()[:36]
        '{"adaptive_sensitivity": false, "ada'
        """
        return settings_json(self)

    @classmethod
    def from_json(cls, text: str) -> AvoiderConfig:
        """The settings a run log's ``settings_json`` records, over the defaults.

        Keys this version does not know (a newer or foreign producer) are ignored; the
        defaults fill what is missing.

        >>> cfg = AvoiderConfig().replace(**{"measurement.sensitivity_db": 4.0})
        >>> AvoiderConfig.from_json(cfg.to_json()) == cfg
        True

        Raises
        ------
        ConfigError
            The text is not a JSON object, or a known setting has an invalid value.
        """
        return settings_from_json(text, cls())


@dataclass(frozen=True)
class Decision:
    """What the avoider decided at one ping.

    Parameters
    ----------
    t_s
        Time of the ping the decision answers (s).
    action
        The command: the avoidance action when ``takeover``, else ``"straight"`` (the helm's
        own command passes through).
    takeover
        Whether the avoider takes control from the helm.
    best_action
        The action of least posterior expected loss, whether or not it took over.
    collision_probability, expected_loss
        Per action name.
    health
        What was wrong with the inputs and how it was handled.
    plan_collision_probability
        ``P(collision | a⁰)``: the helm's own plan when the decision scores it
        (``decision.a0 = "helm_plan"`` and a waypoint), else ``straight``'s. The takeover
        and the release are judged on it.
    side_reversals
        Reversals of the committed side since the avoider took control.
    """

    t_s: float
    action: str
    takeover: bool
    best_action: str
    collision_probability: Mapping[str, float]
    expected_loss: Mapping[str, float]
    health: Health
    plan_collision_probability: float = 0.0
    side_reversals: int = 0


class Avoider:
    """The per-ping pipeline: propagate the map, update it with the ping, choose an action.

    Parameters
    ----------
    geometry
        The sonar layout.
    config
        Settings; defaults if omitted.

    Raises
    ------
    ConfigError
        A configuration that makes no sense for this sonar (for example a horizon beyond
        the map): rejected here, at construction, never at sea.

    Examples
    --------
    >>> import numpy as np
    >>> from fewbeam import NavState, Ping, SonarGeometry
    >>> g = SonarGeometry.paper_9beam()
    >>> av = Avoider(g)
    >>> rng = np.random.default_rng(0)
    >>> for n in range(30):
    ...     level = 60 + 10 * np.log10(rng.standard_exponential((g.n_beams, g.n_bins)))
    ...     d = av.step(Ping(0.1 * n, level), NavState(t_s=0.1 * n, speed_mps=1.5))
    >>> d.action, d.takeover
    ('straight', False)
    """

    _history: _History

    def __init__(self, geometry: SonarGeometry, config: AvoiderConfig | None = None) -> None:
        cfg = AvoiderConfig() if config is None else config
        if not isinstance(cfg, AvoiderConfig):
            raise ConfigError(f"config must be an AvoiderConfig, got {type(cfg).__name__}")
        if not isinstance(geometry, SonarGeometry):
            raise ConfigError(f"geometry must be a SonarGeometry, got {type(geometry).__name__}")
        self._parts = _Parts.build(geometry, cfg)
        self.reset()

    # --------------------------------------------------------------- access
    @property
    def geometry(self) -> SonarGeometry:
        """The sonar layout."""
        return self._parts.geometry

    @property
    def config(self) -> AvoiderConfig:
        """The settings."""
        return self._parts.config

    @property
    def map(self) -> PolarMap:
        """The polar map (read it; do not modify it between steps)."""
        return self._parts.map

    @property
    def propagators(self) -> tuple[Propagator, ...]:
        """The motion propagators, one per grid of the map (their operator caches).

        For tools that warm or time the caches (``fewbeam bench``): they hold no per-ping
        state but their caches, so sharing them does not change the avoider's decisions.
        """
        return self._parts.propagators

    @property
    def decision_maker(self) -> DecisionMaker:
        """The decision maker (its swept-cell operator cache and its hysteresis)."""
        return self._parts.decider

    @property
    def background_db(self) -> FloatArray:
        """The current background estimate (H0), shape ``(n_beams, n_bins)``."""
        return self._parts.background.background_db

    @property
    def sensitivity_db(self) -> FloatArray:
        """The sensitivity Δ per beam now in use (dB), shape ``(n_beams,)``."""
        parts = self._parts
        if parts.config.adaptive_sensitivity and parts.adaptive.ready:
            return parts.adaptive.sensitivity_db
        return np.full(parts.geometry.n_beams, parts.config.measurement.sensitivity_db)

    def occupancy(self) -> Mapping[str, FloatArray]:
        """Occupancy probabilities by grid: ``{"3d": ...}`` or ``{"horizontal", "vertical"}``."""
        return MappingProxyType({g.grid.kind: g.probability() for g in self._parts.map.grids})

    def trajectories(self, speed_mps: float) -> Mapping[str, FloatArray]:
        """The sampled body-frame trajectories per action at a speed (for plots)."""
        return self._parts.decider.trajectories(speed_mps)

    def reset(self) -> None:
        """Forget the map, the background and all history."""
        self._parts.reset()
        self._history = _History.fresh(self._parts.geometry.n_beams)

    # ----------------------------------------------------------------- step
    def step(
        self,
        ping: Ping | object,
        nav: NavState | None = None,
        waypoint: Waypoint | None = None,
        *,
        background_db: npt.ArrayLike | None = None,
    ) -> Decision:
        """Process one ping and decide.

        Parameters
        ----------
        ping
            The ping. Anything that is not a well-formed :class:`~fewbeam.Ping` of this
            sonar's shape is reported (``PING_MALFORMED``) and not used.
        nav
            Navigation at (or just before) the ping; ``None`` if there is none.
        waypoint
            Direction to the mission's current waypoint, for the path-planning cost.
        background_db
            The sonar model's expected background (H0) per beam and bin, when the
            configuration's ``background`` is ``"model"``.

        Returns
        -------
        Decision
            Never raises for bad sensor data: faults are in ``health``.
        """
        return _Step(self._parts, self._history, ping, nav, waypoint, background_db).run()


@dataclass(frozen=True, eq=False)
class _Parts:
    """The avoider's machinery, built once from the sonar and the settings.

    Each stateful part keeps its own state from ping to ping (the map's cells, the
    background estimate, the adaptive statistics, the decision's hysteresis) and forgets
    it in :meth:`reset`; what else one ping leaves for the next is a :class:`_History`.
    """

    geometry: SonarGeometry
    config: AvoiderConfig
    map: PolarMap
    propagators: tuple[Propagator, ...]
    decider: DecisionMaker
    background: BackgroundEstimator
    attribution: CrossBeamAttribution | None
    adaptive: AdaptiveSensitivity

    @classmethod
    def build(cls, geometry: SonarGeometry, cfg: AvoiderConfig) -> _Parts:
        """The parts for this sonar and these settings (a configuration error raises)."""
        polar = PolarMap(
            geometry, cfg.representation, prior=cfg.prior, p_min=cfg.p_min, p_max=cfg.p_max
        )
        model = cfg.measurement
        return cls(
            geometry=geometry,
            config=cfg,
            map=polar,
            propagators=tuple(Propagator(g.grid, cfg.motion) for g in polar.grids),
            decider=DecisionMaker(
                tuple(g.grid for g in polar.grids),
                cfg.decision,
                np.random.default_rng(cfg.decision.trajectory_seed),
            ),
            background=BackgroundEstimator(
                geometry.n_beams,
                geometry.n_bins,
                cfg.background_time_constant_s,
                min_pings=cfg.background_min_pings,
                min_level_db=model.min_level_db,
                max_level_db=model.max_level_db,
            ),
            attribution=CrossBeamAttribution.for_model(geometry, model),
            adaptive=AdaptiveSensitivity(
                geometry.n_beams,
                target_rate=cfg.adaptive_target_rate,
                default_db=max(model.sensitivity_db, _ADAPTIVE_MIN_DEFAULT_DB),
                family=model.family,
                lognormal_mean_offset_db=model.lognormal_mean_offset_db,
            ),
        )

    def reset(self) -> None:
        """Forget the map, the background, the adaptive statistics and the hysteresis."""
        self.map.reset()
        self.background.reset()
        self.adaptive.reset()
        self.decider.reset()


@dataclass(eq=False)
class _History:
    """What one ping leaves for the next, besides the parts' own state.

    Owned by the :class:`Avoider` (a fresh one at each :meth:`Avoider.reset`), read and
    written by each :class:`_Step`.

    Attributes
    ----------
    dead_count
        Consecutive pings each beam has been dead or stuck, shape ``(n_beams,)``.
    dead_count_any
        Whether any ``dead_count`` is non-zero (the usual ping skips the count).
    last_t
        Time of the last ping taken (s), ``None`` before the first.
    tau_residual
        The part of the elapsed time the map has not yet been carried over (s): the
        rounding of the propagation interval, carried on to the next ping.
    last_good_ping_t
        Time of the last ping that updated the map (s), for the ``BLIND`` flag.
    last_speed
        ``(time, speed)`` of the last navigation speed (s, m/s), for the decision while
        the navigation gives none.
    prev_levels
        The last ping's levels, out-of-bounds samples marked NaN: a beam or a whole ping
        equal to them is sent again.
    prev_has_nan
        Whether ``prev_levels`` may hold NaN (a copy with marks, not the ping's own array).
    idle_pings
        Pings since the last one with a usable new time.
    """

    dead_count: npt.NDArray[np.int64]
    dead_count_any: bool = False
    last_t: float | None = None
    tau_residual: float = 0.0
    last_good_ping_t: float | None = None
    last_speed: tuple[float, float] | None = None
    prev_levels: FloatArray | None = None
    prev_has_nan: bool = False
    idle_pings: int = 0

    @classmethod
    def fresh(cls, n_beams: int) -> _History:
        """The history before the first ping."""
        return cls(dead_count=np.zeros(n_beams, dtype=np.int64))

    def restart_clock(self) -> None:
        """Forget the times and the speed: the next ping starts a new clock."""
        self.last_t = None
        self.last_good_ping_t = None
        self.last_speed = None
        self.tau_residual = 0.0


class _Step:
    """One call of :meth:`Avoider.step`: the ping's path, with its health bookkeeping.

    It reads and writes the avoider's :class:`_History` and works its :class:`_Parts`;
    its own attributes live for this one ping.
    """

    def __init__(
        self,
        parts: _Parts,
        history: _History,
        ping: object,
        nav: NavState | None,
        waypoint: Waypoint | None,
        background_db: npt.ArrayLike | None,
    ) -> None:
        self.parts = parts
        self.history = history
        self.cfg = parts.config
        self.ping = ping
        self.nav = nav
        self.waypoint = waypoint
        self.model_background = background_db
        self.flags = HealthFlag.OK
        self.messages: list[str] = []
        self.counts = {"missing": 0, "invalid": 0, "saturated": 0}
        self.dead: tuple[str, ...] = ()
        self.noisy: tuple[str, ...] = ()
        # Levels the background learns when boat-noise rejection changed the map's levels.
        self.background_levels: FloatArray | None = None
        # Whether the screened levels are the ping's own, every sample present and in
        # bounds; whether the background in use has no NaN.
        self.clean = False
        self.background_complete = False
        self.speed = parts.config.nominal_speed_mps

    def flag(self, f: HealthFlag, message: str) -> None:
        self.flags |= f
        self.messages.append(message)

    # ------------------------------------------------------------------ run
    def run(self) -> Decision:
        """Check the ping → motion → propagate → screen the levels → update → decide."""
        history = self.history
        levels, t = self._check_ping()
        if t is not None:
            self._restart_if_clock_jumped_back(t)
        if t is None or (history.last_t is not None and t <= history.last_t):
            return self._decide_without_ping(t)
        tau = 0.0 if history.last_t is None else t - history.last_t
        history.last_t = t
        history.idle_pings = 0
        dist = self._motion(t)
        self._propagate(dist, tau)
        if levels is not None:
            screened = self._screen_levels(levels)
            if np.isfinite(screened).any():
                self._update(screened, t)
                history.last_good_ping_t = t
        return self._decide(t)

    # --------------------------------------------------------------- checks
    def _check_ping(self) -> tuple[FloatArray | None, float | None]:
        g = self.parts.geometry
        ping = self.ping
        if not isinstance(ping, Ping):
            self.flag(
                HealthFlag.PING_MALFORMED, f"ping is a {type(ping).__name__}, not a fewbeam Ping"
            )
            return None, None
        if ping.level_db.shape != (g.n_beams, g.n_bins):
            self.flag(
                HealthFlag.PING_MALFORMED,
                f"ping shape {ping.level_db.shape} is not (n_beams, n_bins) = "
                f"{(g.n_beams, g.n_bins)}",
            )
            return None, ping.t_s
        return ping.level_db, ping.t_s

    def _restart_if_clock_jumped_back(self, t: float) -> None:
        """Far older than the last ping: not a ping out of order but the clock jumping back.

        The time elapsed is unknown, as after a long gap: restart on the new clock from
        the prior (the background estimator needs increasing times).
        """
        history, parts = self.history, self.parts
        last = history.last_t
        if last is not None and last - t > self.cfg.gap_reset_s:
            self.flag(
                HealthFlag.TIME_BACKWARDS,
                f"clock jumped back from t={last:g} s to t={t:g} s: map and "
                "background reset, restarting on the new clock",
            )
            parts.map.reset()
            parts.background.reset()
            history.restart_clock()

    def _decide_without_ping(self, t: float | None) -> Decision:
        """No usable new time (none, a repeat, an older one): decide again on the map."""
        history = self.history
        history.idle_pings += 1
        if t is not None and t == history.last_t:
            self.flag(HealthFlag.PING_DUPLICATE, f"ping at t={t:g} s repeats the last one")
        elif t is not None:
            self.flag(
                HealthFlag.TIME_BACKWARDS,
                f"ping at t={t:g} s is older than the last one at t={history.last_t:g} s: ignored",
            )
        t_now = history.last_t if history.last_t is not None else 0.0
        self._motion(t_now)
        return self._decide(t_now)

    # -------------------------------------------------------- screen levels
    def _screen_levels(self, levels: FloatArray) -> FloatArray:
        """Mark missing, invalid, dead and noisy samples as NaN; count them.

        ``levels`` is the ping's read-only array; it is returned as it is when nothing is
        to be marked (the usual ping), otherwise a copy with the marks. One screen per
        fault, in this order (the health messages follow it).
        """
        row_min, row_max = levels.min(axis=1), levels.max(axis=1)  # NaN if a row has one
        lv = self._mark_out_of_bounds(levels, row_min, row_max)
        self._count_saturated(lv, float(row_max.max()))
        stuck = self._stuck_beams(lv, levels, row_min, row_max)
        repeated, resent = self._repeats_last_ping(lv, levels)
        lv = self._drop_dead_beams(lv, levels, stuck | repeated)
        if resent:  # its evidence is in the map already
            lv = np.full_like(levels, np.nan)
        lv = self._reject_boat_noise(lv, levels)
        self.clean = lv is levels
        return lv

    def _mark_out_of_bounds(
        self, levels: FloatArray, row_min: FloatArray, row_max: FloatArray
    ) -> FloatArray:
        """Count missing samples; mark infinite ones and those outside the bounds as NaN.

        ``row_min``, ``row_max`` are the levels' extremes per beam (NaN where one is
        missing): every sample present and within bounds (the usual ping) returns
        ``levels`` itself, without per-sample masks.
        """
        m = self.cfg.measurement
        # False when a sample is missing: the extremes are NaN.
        if float(row_min.min()) >= m.min_level_db and float(row_max.max()) <= m.max_level_db:
            return levels
        lv = levels.copy()
        missing = np.isnan(lv)
        with np.errstate(invalid="ignore"):
            invalid = ~missing & ~((lv >= m.min_level_db) & (lv <= m.max_level_db))
        if missing.any():
            self.counts["missing"] = int(missing.sum())
            self.flag(HealthFlag.LEVELS_MISSING, f"{self.counts['missing']} samples missing")
        if invalid.any():
            self.counts["invalid"] = int(invalid.sum())
            self.flag(
                HealthFlag.LEVELS_INVALID,
                f"{self.counts['invalid']} samples infinite or outside "
                f"[{m.min_level_db:g}, {m.max_level_db:g}] dB",
            )
            lv[invalid] = np.nan
        return lv

    def _count_saturated(self, lv: FloatArray, peak_db: float) -> None:
        """Count and flag the samples at or above saturation.

        ``peak_db`` is the ping's largest level (NaN if one is missing): when it is
        below saturation, nothing is counted.
        """
        saturation_db = self.cfg.measurement.saturation_db
        if saturation_db is None or peak_db < saturation_db:
            return
        with np.errstate(invalid="ignore"):
            n_sat = int(np.count_nonzero(lv >= saturation_db))
        if n_sat:
            self.counts["saturated"] = n_sat
            self.flag(HealthFlag.SATURATED, f"{n_sat} samples at or above saturation")

    def _stuck_beams(
        self, lv: FloatArray, levels: FloatArray, row_min: FloatArray, row_max: FloatArray
    ) -> npt.NDArray[np.bool_]:
        """The beams dead or stuck in this ping: all missing, or constant over range."""
        if lv is levels:  # every sample present: the extremes per beam are the ping's
            return row_max - row_min <= _STUCK_SPAN_DB
        finite = np.isfinite(lv)
        with np.errstate(invalid="ignore"):
            span = np.nanmax(np.where(finite, lv, -np.inf), axis=1) - np.nanmin(
                np.where(finite, lv, np.inf), axis=1
            )
        stuck: npt.NDArray[np.bool_] = ~finite.any(axis=1) | (span <= _STUCK_SPAN_DB)
        return stuck

    def _repeats_last_ping(
        self, lv: FloatArray, levels: FloatArray
    ) -> tuple[npt.NDArray[np.bool_], bool]:
        """The beams identical to the last ping's (NaN matching NaN), and if all are.

        Every beam repeating the last ping bit for bit under a new time is a re-sent
        ping (flagged): counting its evidence twice would make the map overconfident. A
        single repeating beam is a stuck one. Remembers these levels for the next ping:
        the ping's own read-only array, or a copy of the marks.
        """
        history = self.history
        repeated = np.zeros(self.parts.geometry.n_beams, dtype=np.bool_)
        resent = False
        prev = history.prev_levels
        if prev is not None:
            same = lv == prev
            if lv is not levels or history.prev_has_nan:
                same |= np.isnan(lv) & np.isnan(prev)
            repeated = same.all(axis=1)
            if repeated.all() and (lv is levels or np.isfinite(lv).any()):
                self.flag(
                    HealthFlag.PING_DUPLICATE,
                    "levels identical to the last ping's in every beam (re-sent): not used",
                )
                resent = True
        history.prev_levels = levels if lv is levels else lv.copy()
        history.prev_has_nan = lv is not levels
        return repeated, resent

    def _drop_dead_beams(
        self, lv: FloatArray, levels: FloatArray, dead_now: npt.NDArray[np.bool_]
    ) -> FloatArray:
        """Mark as NaN the beams dead or stuck for ``dead_beam_pings`` pings in a row."""
        history = self.history
        if not (dead_now.any() or history.dead_count_any):
            return lv
        history.dead_count = np.where(dead_now, history.dead_count + 1, 0)
        history.dead_count_any = bool(history.dead_count.any())
        dead = history.dead_count >= self.cfg.dead_beam_pings
        if dead.any():
            names = self.parts.geometry.beam_names
            self.dead = tuple(n for n, d in zip(names, dead, strict=True) if d)
            self.flag(HealthFlag.BEAM_DEAD, f"dead or stuck beams not used: {', '.join(self.dead)}")
            lv = lv.copy() if lv is levels else lv
            lv[dead] = np.nan
        return lv

    def _reject_boat_noise(self, lv: FloatArray, levels: FloatArray) -> FloatArray:
        """Leave out beam-pings raised by broadband noise; read a weaker raise off them.

        A raise of the beam-ping's level over range above ``noise_rejection_db`` marks
        it NaN (flagged ``BEAM_NOISE``); a smaller but significant one (beyond 2.5
        standard errors) is subtracted, so that it adds no evidence while an echo at one
        range still stands out (``docs/replay.md``).
        """
        cfg, background = self.cfg, self.parts.background
        if not (cfg.boat_noise_rejection and background.ready):
            return lv
        # Broadband noise is part of the background (H0), not an obstacle: the estimator
        # learns every beam-ping as received, flagged or lifted, so that it catches up
        # with lasting noise and the test below only covers its lag. Only the map reads
        # the noise-screened levels.
        self.background_levels = lv.copy()
        lv = lv.copy() if lv is levels else lv
        raise_db, n_levels = _broadband_raise_db(lv, background.background_db_view())
        noisy = raise_db > cfg.noise_rejection_db
        lift = ~noisy & (raise_db > _NOISE_RAISE_SIGNIFICANT_DB / np.sqrt(np.maximum(n_levels, 1)))
        lv[lift] -= raise_db[lift, None]
        if noisy.any():
            names = self.parts.geometry.beam_names
            self.noisy = tuple(n for n, d in zip(names, noisy, strict=True) if d)
            self.flag(
                HealthFlag.BEAM_NOISE,
                f"beams dominated by broadband noise not read as obstacles: "
                f"{', '.join(self.noisy)}",
            )
            lv[noisy] = np.nan
        return lv

    # ---------------------------------------------------------------- motion
    def _motion(self, t: float) -> MotionDistribution:
        """The velocity distribution for this interval; sets the speed for the decision."""
        usable = self._usable_nav(t)
        dist = motion_distribution_from_nav(usable, self.cfg.motion)
        self.speed = self._decision_speed(usable, t)
        return dist

    def _usable_nav(self, t: float) -> NavState | None:
        """The navigation if it is usable at ``t``, else ``None`` (and the fault flagged)."""
        cfg, nav = self.cfg, self.nav
        if nav is None:
            self.flag(HealthFlag.NAV_MISSING, "no navigation: wide motion distributions")
        elif not isinstance(nav, NavState):
            self.flag(HealthFlag.NAV_MISSING, f"navigation is a {type(nav).__name__}: ignored")
        elif nav.t_s - t > cfg.nav_max_age_s:
            self.flag(
                HealthFlag.NAV_IMPLAUSIBLE,
                f"navigation time {nav.t_s:g} s is {nav.t_s - t:.3g} s ahead of the ping: "
                "wide motion distributions",
            )
        elif t - nav.t_s > cfg.nav_max_age_s:
            self.flag(
                HealthFlag.NAV_STALE,
                f"navigation {t - nav.t_s:.3g} s old (limit {cfg.nav_max_age_s:g} s): wide "
                "motion distributions",
            )
        elif (bad := self._implausible(nav)) is not None:
            self.flag(
                HealthFlag.NAV_IMPLAUSIBLE, f"implausible navigation {bad}: wide distributions"
            )
        else:
            return nav
        return None

    def _decision_speed(self, usable: NavState | None, t: float) -> float:
        """The navigation's speed, else the last one for a while, else the nominal one.

        Remembers the navigation's speed; clipped to ``[0, decision.max_speed_mps]``.
        """
        cfg, history = self.cfg, self.history
        if usable is not None and usable.speed_mps is not None:
            speed = float(usable.speed_mps)
            history.last_speed = (t, speed)
        elif history.last_speed is not None and t - history.last_speed[0] < _SPEED_MEMORY_S:
            speed = history.last_speed[1]
        else:
            speed = cfg.nominal_speed_mps
        return min(max(speed, 0.0), cfg.decision.max_speed_mps)

    def _implausible(self, nav: NavState) -> str | None:
        """The first implausible field as ``name=value``, or ``None``.

        Spreads are limits too: a huge std would spread the map over kilometres.
        """
        cfg = self.cfg
        speed = nav.speed_mps
        if speed is not None and not _LOWEST_PLAUSIBLE_SPEED_MPS <= speed <= cfg.max_speed_mps:
            return f"speed_mps={speed:g}"
        limits = (
            ("yaw_rate_rps", cfg.max_rate_rps),
            ("pitch_rate_rps", cfg.max_rate_rps),
            ("sway_mps", cfg.max_speed_mps),
            ("heave_mps", cfg.max_speed_mps),
            ("speed_std_mps", cfg.max_speed_mps),
            ("sway_std_mps", cfg.max_speed_mps),
            ("heave_std_mps", cfg.max_speed_mps),
            ("yaw_rate_std_rps", cfg.max_rate_rps),
            ("pitch_rate_std_rps", cfg.max_rate_rps),
        )
        for name, limit in limits:
            v = getattr(nav, name)
            if v is not None and abs(v) > limit:
                return f"{name}={v:g}"
        return None

    # ------------------------------------------------------------- propagate
    def _propagate(self, dist: MotionDistribution, tau: float) -> None:
        """Carry the map over ``tau`` s; after a gap, age it toward the prior or reset it."""
        cfg, parts = self.cfg, self.parts
        if tau <= 0.0:
            return
        if tau > cfg.gap_reset_s:
            self.flag(
                HealthFlag.TIME_GAP,
                f"{tau:.3g} s since the last ping (> {cfg.gap_reset_s:g} s): "
                "map reset to the prior",
            )
            parts.map.reset()
            self.history.tau_residual = 0.0
            return
        tau_q = self._quantised_interval(tau)
        if tau_q > 0.0:
            for grid, prop in zip(parts.map.grids, parts.propagators, strict=True):
                # The map's own state and distribution: valid by construction, not re-checked.
                p = prop.propagate(
                    grid.probability(copy=False), dist, tau_q, cfg.prior, check=False
                )
                grid.set_probability(p, check=False)
        interval = parts.geometry.ping_interval_s
        if tau > cfg.gap_pings * interval:
            factor = math.exp(-(tau - interval) / cfg.aging_time_constant_s)
            self.flag(
                HealthFlag.TIME_GAP,
                f"{tau:.3g} s since the last ping: map aged toward the prior (x{factor:.3g})",
            )
            for grid in parts.map.grids:
                lo = grid.prior_log_odds
                grid.set_log_odds(lo + (grid.log_odds - lo) * factor)

    def _quantised_interval(self, tau: float) -> float:
        """The interval the map is carried over: ``tau`` plus the rest, on a lattice.

        The lattice is ``interval_quantum_s``, with the rounding carried to the next ping
        (error diffusion): a jittering ping clock then meets the same few intervals, so
        the motion operators it needs recur and stay cached, while the map is never more
        than half a quantum (one lattice step of displacement at the highest plausible
        speed) behind or ahead of the pings' own time.
        """
        history = self.history
        quantum = self.cfg.interval_quantum_s
        carried = tau + history.tau_residual
        tau_q = max(0.0, round(carried / quantum) * quantum)
        history.tau_residual = carried - tau_q
        return tau_q

    # ---------------------------------------------------------------- update
    def _background_for(self) -> FloatArray | None:
        """The background (H0) the likelihood reads, or ``None`` while it warms up."""
        cfg, g, background = self.cfg, self.parts.geometry, self.parts.background
        if cfg.background == "model" and self.model_background is not None:
            try:  # any object: a malformed background is flagged, never raised
                raw = np.asarray(self.model_background)
                bg = np.empty(0) if np.iscomplexobj(raw) else np.asarray(raw, dtype=np.float64)
            except Exception:
                bg = np.empty(0)
            if bg.shape == (g.n_beams, g.n_bins) and np.isfinite(bg).all():
                self.background_complete = True
                return bg
            self.flag(
                HealthFlag.BACKGROUND_INVALID,
                "the supplied background is malformed: the estimate is used instead",
            )
        elif cfg.background == "model":
            self.flag(HealthFlag.BACKGROUND_INVALID, "no background supplied: the estimate is used")
        if not background.ready:
            return None
        self.background_complete = background.complete
        bg = background.background_db_view()
        if cfg.background_dilation_bins:
            return dilated_background_db(bg, cfg.background_dilation_bins)
        return bg

    def _update(self, levels: FloatArray, t: float) -> None:
        """Add the ping's evidence to the map; let the background learn the ping."""
        cfg = self.cfg
        bg = self._background_for()
        if bg is None:
            self.flag(
                HealthFlag.BACKGROUND_WARMUP,
                f"background estimate warming up ({cfg.background_min_pings} pings): "
                "ping not used for the map",
            )
            exclude = None
        else:
            exclude = self._add_evidence(levels, bg, t)
        learn = levels if self.background_levels is None else self.background_levels
        self.parts.background.update(learn, t, exclude=exclude, check=False)

    def _add_evidence(self, levels: FloatArray, bg: FloatArray, t: float) -> npt.NDArray[np.bool_]:
        """The Bayes update of the map with the ping; returns the samples read as obstacles.

        Those samples (log-likelihood ratio above ``_EXCLUDE_LLR``) are not learnt as
        background.
        """
        parts, model = self.parts, self.cfg.measurement
        adaptive = self.cfg.adaptive_sensitivity and parts.adaptive.ready
        sens = parts.adaptive.sensitivity_db[:, np.newaxis] if adaptive else model.sensitivity_db
        # The screened levels are NaN or within the model's bounds: valid wherever the
        # background is known too (the checks of log_likelihood_ratio hold). A clean
        # ping on a complete background is valid everywhere.
        valid: npt.NDArray[np.bool_] | None = None
        if not (self.clean and self.background_complete):
            valid = ~np.isnan(levels)
            valid &= ~np.isnan(bg)
        sat = model.saturation_db
        saturated: npt.NDArray[np.bool_] | None = None
        if sat is not None:
            saturated = levels >= sat if valid is None else valid & (levels >= sat)
        llr = llr_values(levels, bg, model, sens, valid, saturated)
        if self.cfg.adaptive_sensitivity:
            parts.adaptive.update(levels, bg, t)
        evidence = llr
        if parts.attribution is not None:
            # Leakage of a bright echo into the other beams is explained by the patterns:
            # it is no evidence for their sectors.
            evidence = parts.attribution.evidence(levels, bg, model, sens, valid, saturated, llr)
        # Zero where not valid: adding it changes nothing, so no mask is needed.
        parts.map.add_beam_log_likelihood_ratio(evidence, check=False)
        # Do not learn as background what the ping itself says is an obstacle. Only strong
        # evidence is left out (an H0 sample passes 5 nats with probability about 2.5e-4
        # at 7 dB), so the estimate is not biased low. The per-beam evidence decides:
        # leakage is not background either.
        exclude: npt.NDArray[np.bool_] = llr > _EXCLUDE_LLR
        return exclude

    # ---------------------------------------------------------------- decide
    def _decide(self, t: float) -> Decision:
        """Choose on the map as it stands; the decision carries this step's health."""
        parts, history = self.parts, self.history
        idle_s = history.idle_pings * parts.geometry.ping_interval_s  # pings without a usable time
        last_good = history.last_good_ping_t
        if last_good is None or t - last_good + idle_s > self.cfg.blind_after_s:
            self.flag(HealthFlag.BLIND, "no usable ping recently: deciding on the aged map")
        relative = self._relative_waypoint()
        result: DecisionResult = parts.decider.choose(
            tuple(grid.probability(copy=False) for grid in parts.map.grids),
            self.speed,
            relative,
            plan=self._helm_plan(relative),
            check=False,
        )
        return Decision(
            t_s=t,
            action=result.action,
            takeover=result.takeover,
            best_action=result.best_action,
            collision_probability=result.collision_probability,
            expected_loss=result.expected_loss,
            health=Health(
                self.flags,
                tuple(self.messages),
                self.counts["missing"],
                self.counts["invalid"],
                self.counts["saturated"],
                self.dead,
                self.noisy,
            ),
            plan_collision_probability=result.plan_collision_probability,
            side_reversals=result.side_reversals,
        )

    def _helm_plan(self, relative: tuple[float, float] | None) -> HelmPlan | None:
        """The helm's plan relative to the vehicle, from a usable waypoint (else ``None``).

        With the mission line (``Waypoint.track_heading_rad``): line-of-sight guidance
        back to it; without: the turn towards the waypoint. A malformed track is flagged
        and the plain waypoint is used.
        """
        if relative is None or self.cfg.decision.a0 != "helm_plan":
            return None
        wp, nav = self.waypoint, self.nav
        if not (isinstance(wp, Waypoint) and isinstance(nav, NavState)) or nav.heading_rad is None:
            return None  # _relative_waypoint returned None already; kept for the types
        dyaw, dpitch = relative
        track = wp.track_heading_rad
        if track is None:
            return HelmPlan(dyaw, 0.0, math.inf, dpitch)
        lookahead = _DEFAULT_LOOKAHEAD_M if wp.lookahead_m is None else wp.lookahead_m
        if not (
            is_finite_real(track)
            and is_finite_real(wp.cross_track_m)
            and is_finite_real(lookahead)
            and lookahead > 0
        ):
            self.flag(
                HealthFlag.WAYPOINT_UNUSABLE,
                "waypoint track ignored (needs a finite heading, cross-track and look-ahead > 0)",
            )
            return HelmPlan(dyaw, 0.0, math.inf, dpitch)
        two_pi = 2 * math.pi
        rel = (track % two_pi - nav.heading_rad % two_pi + math.pi) % two_pi - math.pi
        # Far from the line the cross-track is capped (the guidance heads for it at about
        # 90 deg from the line anyway); the plan's cache stays bounded.
        cap = _CROSS_TRACK_CAP_LOOKAHEADS * lookahead
        cross = max(-cap, min(cap, float(wp.cross_track_m)))
        return HelmPlan(rel, cross, float(lookahead), dpitch)

    def _relative_waypoint(self) -> tuple[float, float] | None:
        wp, nav = self.waypoint, self.nav
        if wp is None:
            return None
        if (
            not isinstance(wp, Waypoint)
            or not isinstance(nav, NavState)
            or nav.heading_rad is None
            or not (is_finite_real(wp.heading_rad) and is_finite_real(wp.pitch_rad))
        ):
            self.flag(
                HealthFlag.WAYPOINT_UNUSABLE,
                "waypoint ignored (needs a Waypoint and a navigation heading)",
            )
            return None
        # Reduce each angle first: the difference of two huge finite headings can overflow.
        two_pi = 2 * math.pi
        dyaw = (wp.heading_rad % two_pi - nav.heading_rad % two_pi + math.pi) % two_pi - math.pi
        dpitch = wp.pitch_rad - (nav.pitch_rad or 0.0)
        return dyaw, max(-math.pi / 2, min(math.pi / 2, dpitch))


def _broadband_raise_db(
    lv: FloatArray, background_db: FloatArray
) -> tuple[FloatArray, npt.NDArray[np.intp]]:
    """Each beam-ping's broadband raise over the background (dB), and its levels' count.

    The raise is the median over range of the levels' excess over the background plus
    :data:`_FADED_MEDIAN_BELOW_MEAN_DB` (``-inf`` for a beam without a level): an echo a
    few bins long does not move the median, broadband noise does.
    """
    excess = np.where(np.isfinite(lv), lv - background_db, np.nan)
    finite = np.isfinite(excess)
    whole = finite.all(axis=1)  # rows without a hole: the plain (fast) median
    rows = finite.any(axis=1) & ~whole  # nanmedian warns on an all-NaN row
    median = np.full(lv.shape[0], np.nan)
    if whole.any():
        median[whole] = np.median(excess[whole], axis=1)
    if rows.any():
        median[rows] = np.nanmedian(excess[rows], axis=1)
    raise_db: FloatArray = np.nan_to_num(median, nan=-np.inf) + _FADED_MEDIAN_BELOW_MEAN_DB
    return raise_db, finite.sum(axis=1)
