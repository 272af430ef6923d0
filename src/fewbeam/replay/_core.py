"""Open-loop replay of a recorded run through the avoider, one pass per setting.

The vehicle's recorded path stays as it was: each ping of the log, with the navigation
sample nearest to it in time, goes through a fresh :class:`fewbeam.Avoider` built from the
setting, with no waypoint by default (as in the paper's post-processing, the path planner
is left out of the cost: the commands are purely reactive, c = 0 in effect, and a⁰ is
``straight``). With ``planner=True`` the mission guidance of the recorded run is flown
again along the recorded navigation (:func:`planner_waypoints`): each ping gets the
waypoint and the helm's line the closed loop gave the avoider, so the waypoint cost and
the helm's plan as a⁰ come back. The decisions of each setting come
back as an :class:`fewbeam.io.Avoidance` record beside the per-beam sensitivity in use,
the beams flagged as noisy, the map at a chosen snapshot time and the metrics.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from fewbeam.avoider import Avoider, AvoiderConfig, Decision, Waypoint
from fewbeam.checks import PYTHON_REAL, is_real
from fewbeam.errors import InputError
from fewbeam.health import HEALTH_FLAG_NAMES
from fewbeam.io import Avoidance, RunLog
from fewbeam.map import PolarMap
from fewbeam.navigation import NavState
from fewbeam.replay._metrics import decision_metrics, in_corridor_ned, target_ranges_m
from fewbeam.replay._settings import ReplaySetting, avoider_config, config_from_settings_json
from fewbeam.sonar import Ping

__all__ = [
    "DEFAULT_SNAPSHOT_RANGE_M",
    "HEALTH_FLAG_NAMES",
    "ReplayResult",
    "SettingResult",
    "TruthView",
    "config_json",
    "planner_waypoints",
    "recorded_metrics",
    "replay_log",
    "truth_view",
]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
Progress = Callable[[int, int], None]

#: Range to the target of the default map snapshot (m): the paper's figure of the map
#: "21 meters away" from the target.
DEFAULT_SNAPSHOT_RANGE_M = 21.0
#: A slice of the polar map: the horizontal fan's sectors or the vertical fan's.
Plane = Literal["horizontal", "vertical"]
#: Occupancy above which a beam's cell at the target's range counts as a detection.
DETECTION_PROBABILITY = 0.5
#: Half-width of the range window around the target in which a beam's cells are read (m).
DETECTION_WINDOW_M = 1.5
#: Default corridor half-width when the log's configuration gives none (m).
DEFAULT_CORRIDOR_HALF_WIDTH_M = 10.0


def config_json(config: AvoiderConfig) -> str:
    """The avoider settings as JSON text, in the run log's ``settings_json`` form."""
    return config.to_json()


@dataclass(frozen=True, eq=False)
class TruthView:
    """What the log's truth says per ping, on the vehicle's recorded path.

    Parameters
    ----------
    in_corridor
        Some target is in the corridor ahead, ``(n_pings,)``.
    clearance_m
        Hull-to-target clearance (m), ``(n_pings,)``.
    target_range_m
        Range to the nearest target in the corridor (m), NaN when none, ``(n_pings,)``.
    nearest_range_m
        Range to the nearest target, in the corridor or not (m), ``(n_pings,)``.
    corridor_half_width_m
        The corridor half-width used (m).
    """

    in_corridor: BoolArray
    clearance_m: FloatArray
    target_range_m: FloatArray
    nearest_range_m: FloatArray
    corridor_half_width_m: float


def _corridor_half_width(log: RunLog) -> float:
    try:
        cfg = json.loads(log.provenance.configuration_json)
        value = cfg["metrics"]["corridor_half_width_m"]
    except (KeyError, TypeError, ValueError):
        return DEFAULT_CORRIDOR_HALF_WIDTH_M
    ok = is_real(value, kinds=PYTHON_REAL) and value > 0
    return float(value) if ok else DEFAULT_CORRIDOR_HALF_WIDTH_M


def truth_view(log: RunLog, corridor_half_width_m: float | None = None) -> TruthView | None:
    """The truth of a log along its recorded path, or ``None`` when it has none."""
    truth = log.truth
    if truth is None or truth.n_targets == 0:
        return None
    nav = log.navigation
    idx = nav.nearest_index(log.ping_time_s)
    pos = np.stack([nav.column(c)[idx] for c in ("north_m", "east_m", "depth_m")], axis=1)
    att = np.stack([nav.column(c)[idx] for c in ("roll_rad", "pitch_rad", "heading_rad")], axis=1)
    att = np.nan_to_num(att, nan=0.0)
    half = _corridor_half_width(log) if corridor_half_width_m is None else corridor_half_width_m
    tp = truth.target_position_ned_m
    corridor = in_corridor_ned(pos, att, tp, log.geometry.max_range_m, half)
    ranges = target_ranges_m(pos, tp)
    with np.errstate(invalid="ignore"):
        ahead = np.where(corridor, ranges, np.inf).min(axis=1)
    return TruthView(
        in_corridor=np.asarray(corridor.any(axis=1), dtype=np.bool_),
        clearance_m=np.asarray(truth.clearance_m, dtype=np.float64),
        target_range_m=np.where(np.isfinite(ahead), ahead, np.nan),
        nearest_range_m=np.nanmin(np.where(np.isnan(ranges), np.inf, ranges), axis=1),
        corridor_half_width_m=half,
    )


@dataclass(frozen=True, eq=False)
class SettingResult:
    """What one setting would have done over the whole log.

    Parameters
    ----------
    setting
        The setting.
    config
        The avoider configuration it made.
    avoidance
        Per-ping decisions (an :class:`~fewbeam.io.Avoidance` record; ``settings_json``
        holds ``config``).
    sensitivity_db
        Δ per ping and beam in use after each step (dB), ``(n_pings, n_beams)`` (constant
        unless adaptive sensitivity is on).
    noisy_beams
        Beams left out as dominated by broadband noise, ``(n_pings, n_beams)`` bool.
    snapshot
        Occupancy by grid kind at the replay's snapshot ping, or ``None``.
    detection_index
        Per beam, the first ping of detection (module ``_metrics``), -1 when none or
        without truth, ``(n_beams,)``.
    metrics
        JSON-ready metrics (``docs/replay.md``).
    """

    setting: ReplaySetting
    config: AvoiderConfig
    avoidance: Avoidance
    sensitivity_db: FloatArray
    noisy_beams: BoolArray
    snapshot: Mapping[str, FloatArray] | None
    detection_index: npt.NDArray[np.int64]
    metrics: dict[str, Any]

    @property
    def commands(self) -> list[str]:
        """The command per ping (``""`` where the helm had control)."""
        return [
            a if t else ""
            for a, t in zip(self.avoidance.action, self.avoidance.takeover, strict=True)
        ]


@dataclass(frozen=True, eq=False)
class ReplayResult:
    """A replay: the log, each setting's result, the snapshot time and the truth view.

    Parameters
    ----------
    log
        The replayed run.
    results
        One per setting, in order.
    snapshot_index
        Ping of the map snapshot (``None`` when there was none to take).
    truth
        The truth along the path, or ``None``.
    recorded_metrics
        The recorded run's own metrics (when the log has an Avoidance group), else ``None``.
    """

    log: RunLog
    results: tuple[SettingResult, ...]
    snapshot_index: int | None
    truth: TruthView | None
    recorded_metrics: dict[str, Any] | None

    @property
    def snapshot_target_range_m(self) -> float | None:
        """Range from the vehicle to the target at the snapshot ping (m), without truth ``None``."""
        if self.snapshot_index is None or self.truth is None:
            return None
        r = float(self.truth.target_range_m[self.snapshot_index])
        return r if np.isfinite(r) else None

    def snapshot_beams(
        self, result: SettingResult, plane: Plane | None = "horizontal"
    ) -> list[str] | None:
        """The beams whose map cells hold the target at the snapshot (the paper's 21 m table).

        A beam holds it when one of its sectors' cells within ``DETECTION_WINDOW_M`` of the
        target's range at the snapshot is above ``DETECTION_PROBABILITY`` (the detection rule
        of the per-beam ``detection`` table). ``plane`` keeps one slice of the map, as the
        paper's figure shows the horizontal one: ``"horizontal"`` (default) the horizontal
        map's sectors (the beams of the horizontal fan, ``C`` and ``H±k``), ``"vertical"``
        the vertical one's, ``None`` every sector. ``None`` without a snapshot or truth.
        """
        r = self.snapshot_target_range_m
        if r is None or result.snapshot is None:
            return None
        polar_map = PolarMap(self.log.geometry, result.config.representation)
        probs = [result.snapshot[g.grid.kind] for g in polar_map.grids]
        held = _beams_holding(polar_map, probs, _beam_cells(polar_map, plane), r)
        names = self.log.geometry.beam_names
        return [names[b] for b in sorted(held)]

    @property
    def snapshot_time_s(self) -> float | None:
        """Time of the snapshot ping (s)."""
        return (
            None
            if self.snapshot_index is None
            else float(self.log.ping_time_s[self.snapshot_index])
        )


def _nav_states(log: RunLog) -> list[NavState | None]:
    nav = log.navigation
    if nav.n_nav == 0:
        return [None] * log.n_pings
    idx = nav.nearest_index(log.ping_time_s)
    cache: dict[int, NavState] = {}
    out: list[NavState | None] = []
    for i in idx.tolist():
        if i not in cache:
            cache[i] = nav.nav_state(i)
        out.append(cache[i])
    return out


def planner_waypoints(log: RunLog) -> list[Waypoint | None]:
    """The waypoint the recorded run's mission guidance gave at every ping.

    The mission is rebuilt from the log's scenario configuration
    (``provenance.configuration_json``'s ``mission`` table, as :func:`fewbeam.scenario.
    build_mission` reads it) and its line-of-sight guidance is updated at the recorded
    navigation's position nearest each ping, as the closed loop does (the first segment
    starts at the first position). A ping whose navigation has no finite position gets
    ``None`` (no waypoint cost then).

    Raises
    ------
    InputError
        The log's configuration holds no valid scenario with a mission, or its navigation
        has no north, east and depth.
    """
    from fewbeam.errors import ConfigError
    from fewbeam.scenario import build_mission, scenario_from_dict
    from fewbeam.vehicle import LOSGuidance, avoider_waypoint

    where = "replay with the path planner"
    try:
        config = json.loads(log.provenance.configuration_json)
    except ValueError as exc:
        raise InputError(f"{where}: the log's configuration_json is not JSON ({exc})") from None
    if not isinstance(config, dict) or "mission" not in config:
        raise InputError(
            f"{where}: the log's configuration holds no [mission] table "
            f"(source {log.provenance.source!r}); replay it without the planner"
        )
    try:
        scenario = scenario_from_dict(config, source="run log configuration")
        mission = build_mission(scenario)
    except (ConfigError, InputError) as exc:
        raise InputError(f"{where}: the log's mission cannot be rebuilt: {exc}") from None
    nav = log.navigation
    if nav.north_m is None or nav.east_m is None or nav.depth_m is None or nav.n_nav == 0:
        raise InputError(f"{where}: the log's navigation has no north, east and depth")
    guidance = LOSGuidance.from_mission(mission, lookahead_m=scenario.mission.lookahead_m)
    idx = nav.nearest_index(log.ping_time_s)
    out: list[Waypoint | None] = []
    for i in idx.tolist():
        pos = np.array([nav.north_m[i], nav.east_m[i], nav.depth_m[i]], dtype=np.float64)
        if not np.isfinite(pos).all():
            out.append(None)
            continue
        out.append(avoider_waypoint(guidance, guidance.update(pos), pos))
    return out


def _beams_holding(
    polar_map: PolarMap,
    probs: Sequence[FloatArray],
    cells: Sequence[tuple[int, int, int, int]],
    range_m: float,
) -> set[int]:
    """Beams (rows) with a cell within ``DETECTION_WINDOW_M`` of ``range_m`` above
    ``DETECTION_PROBABILITY``: the replay's detection rule."""
    held: set[int] = set()
    for gi, j, k, b in cells:
        near = np.abs(polar_map.grids[gi].grid.range_centres_m - range_m) <= DETECTION_WINDOW_M
        if near.any() and float(probs[gi][j, k, near].max()) > DETECTION_PROBABILITY:
            held.add(b)
    return held


def _beam_cells(polar_map: PolarMap, plane: Plane | None = None) -> list[tuple[int, int, int, int]]:
    """``(grid index, j, k, beam row)`` for every observed sector of every grid, or of one
    slice of the map: the grid of that kind (2 x 2-D), or the beams of that fan (3-D: zero
    elevation for the horizontal slice, zero azimuth for the vertical one)."""
    beams = polar_map.geometry.beams
    fan = {
        b
        for b, beam in enumerate(beams)
        if abs(beam.elevation_rad if plane == "horizontal" else beam.azimuth_rad) < 1e-9
    }
    out = []
    for gi, g in enumerate(polar_map.grids):
        kind = g.grid.kind
        if plane is not None and kind != "3d" and kind != plane:
            continue
        sb = g.grid.sector_beam
        for j, k in zip(*np.nonzero(sb >= 0), strict=True):
            b = int(sb[j, k])
            if plane is None or kind != "3d" or b in fan:
                out.append((gi, int(j), int(k), b))
    return out


def _snapshot_index(
    log: RunLog, truth: TruthView | None, snapshot_time_s: float | None
) -> int | None:
    if snapshot_time_s is not None:
        return int(np.argmin(np.abs(log.ping_time_s - snapshot_time_s)))
    if truth is not None:
        r = truth.target_range_m
        hit = np.flatnonzero(np.nan_to_num(r, nan=np.inf) <= DEFAULT_SNAPSHOT_RANGE_M)
        if hit.size:
            return int(hit[0])
    if log.avoidance is not None and log.avoidance.takeover.any():
        return int(np.argmax(log.avoidance.takeover))
    return None


def recorded_config(log: RunLog, base: AvoiderConfig | None = None) -> AvoiderConfig:
    """The settings a replay starts from: ``base``, else the log's recorded ones (with
    ``background = "estimated"``: a log holds no model background), else the defaults."""
    if base is not None:
        return base
    cfg = AvoiderConfig()
    if log.avoidance is not None:
        cfg = config_from_settings_json(log.avoidance.settings_json)
    if cfg.background == "model":  # a log holds no model background: estimate it
        cfg = cfg.replace(background="estimated")
    return cfg


class _Pass:
    """One setting's pass over the log."""

    def __init__(self, log: RunLog, setting: ReplaySetting, config: AvoiderConfig) -> None:
        self.log = log
        self.setting = setting
        self.config = config
        self.avoider = Avoider(log.geometry, config)
        self.cells = _beam_cells(self.avoider.map)
        self.decisions: list[Decision] = []
        self.sens = np.empty((log.n_pings, log.geometry.n_beams))
        self.noisy = np.zeros((log.n_pings, log.geometry.n_beams), dtype=np.bool_)
        self.detection = np.full(log.geometry.n_beams, -1, dtype=np.int64)
        self.snapshot: dict[str, FloatArray] | None = None
        self.beam_index = {n: b for b, n in enumerate(log.geometry.beam_names)}

    def step(
        self,
        i: int,
        ping: Ping,
        nav: NavState | None,
        waypoint: Waypoint | None,
        truth: TruthView | None,
        snapshot_index: int | None,
    ) -> None:
        av = self.avoider
        d = av.step(ping, nav, waypoint)
        self.decisions.append(d)
        self.sens[i] = av.sensitivity_db
        for name in d.health.noisy_beams:
            self.noisy[i, self.beam_index[name]] = True
        if i == snapshot_index:
            self.snapshot = {k: v.copy() for k, v in av.occupancy().items()}
        if truth is not None and truth.in_corridor[i] and (self.detection < 0).any():
            probs = [g.probability() for g in av.map.grids]
            held = _beams_holding(av.map, probs, self.cells, float(truth.target_range_m[i]))
            for b in held:
                if self.detection[b] < 0:
                    self.detection[b] = i

    def result(self, truth: TruthView | None) -> SettingResult:
        log, cfg = self.log, self.config
        names = cfg.decision.actions
        ds = self.decisions
        avoidance = Avoidance(
            action_names=names,
            action=tuple(d.action for d in ds),
            takeover=np.array([d.takeover for d in ds], dtype=np.bool_),
            best_action=tuple(d.best_action for d in ds),
            collision_probability=np.array(
                [[d.collision_probability[a] for a in names] for d in ds]
            ).reshape(len(ds), len(names)),
            expected_loss=np.array([[d.expected_loss[a] for a in names] for d in ds]).reshape(
                len(ds), len(names)
            ),
            health=np.array([int(d.health.flags) for d in ds], dtype=np.uint32),
            health_flag_names=HEALTH_FLAG_NAMES,
            settings_json=config_json(cfg),
        )
        metrics = _setting_metrics(log, avoidance, truth)
        metrics.update(
            _detection_metrics(log, self.detection, truth),
            sensitivity_db=self.setting.sensitivity_db
            if self.setting.sensitivity_db is not None
            else cfg.measurement.sensitivity_db,
            settings=dict(self.setting.overrides),
            label=self.setting.name,
            recorded=False,
            adaptive_sensitivity=cfg.adaptive_sensitivity,
            boat_noise_rejection=cfg.boat_noise_rejection,
            mean_sensitivity_db_per_beam={
                n: round(float(v), 3)
                for n, v in zip(log.geometry.beam_names, self.sens.mean(axis=0), strict=True)
            }
            if log.n_pings
            else {},
            noisy_beam_pings=int(self.noisy.any(axis=1).sum()),
        )
        return SettingResult(
            setting=self.setting,
            config=cfg,
            avoidance=avoidance,
            sensitivity_db=self.sens,
            noisy_beams=self.noisy,
            snapshot=self.snapshot,
            detection_index=self.detection,
            metrics=metrics,
        )


def _setting_metrics(log: RunLog, avoidance: Avoidance, truth: TruthView | None) -> dict[str, Any]:
    return decision_metrics(
        log.ping_time_s,
        log.geometry.ping_interval_s,
        list(avoidance.action),
        avoidance.takeover,
        action_names=avoidance.action_names,
        any_in_corridor=None if truth is None else truth.in_corridor,
        clearance_m=None if truth is None else truth.clearance_m,
    )


def _detection_metrics(
    log: RunLog, detection: npt.NDArray[np.int64], truth: TruthView | None
) -> dict[str, Any]:
    if truth is None:
        return {
            "detection": None,
            "first_map_detection_time_s": None,
            "first_map_detection_range_m": None,
        }
    per_beam: dict[str, dict[str, float | None]] = {}
    for b, name in enumerate(log.geometry.beam_names):
        i = int(detection[b])
        per_beam[name] = {
            "time_s": None if i < 0 else round(float(log.ping_time_s[i]), 6),
            "range_m": None if i < 0 else round(float(truth.target_range_m[i]), 6),
        }
    hits = detection[detection >= 0]
    first = int(hits.min()) if hits.size else None
    return {
        "detection": per_beam,
        "first_map_detection_time_s": None
        if first is None
        else round(float(log.ping_time_s[first]), 6),
        "first_map_detection_range_m": None
        if first is None
        else round(float(truth.target_range_m[first]), 6),
    }


def recorded_metrics(log: RunLog, truth: TruthView | None) -> dict[str, Any] | None:
    """The recorded run's own metrics (its Avoidance group), or ``None`` without one."""
    av = log.avoidance
    if av is None:
        return None
    metrics = _setting_metrics(log, av, truth)
    try:
        sens: float | None = config_from_settings_json(av.settings_json).measurement.sensitivity_db
        adaptive = bool(json.loads(av.settings_json).get("adaptive_sensitivity", False))
        noise = bool(json.loads(av.settings_json).get("boat_noise_rejection", False))
    except Exception:  # a foreign producer's settings: report what is known
        sens, adaptive, noise = None, False, False
    metrics.update(
        detection=None,
        first_map_detection_time_s=None,
        first_map_detection_range_m=None,
        sensitivity_db=sens,
        settings="recorded",
        label="recorded run",
        recorded=True,
        adaptive_sensitivity=adaptive,
        boat_noise_rejection=noise,
    )
    return metrics


def replay_log(
    log: RunLog,
    settings: Sequence[ReplaySetting],
    *,
    base_config: AvoiderConfig | None = None,
    snapshot_time_s: float | None = None,
    corridor_half_width_m: float | None = None,
    progress: Progress | None = None,
    planner: bool = False,
) -> ReplayResult:
    """Re-run the avoider open loop on a log's pings and navigation, once per setting.

    Parameters
    ----------
    log
        The recorded run.
    settings
        The settings to compare (at least one).
    base_config
        Settings the overrides apply to; default the ones recorded in the log's Avoidance
        group (with ``background = "estimated"``, as a log holds no model background), or
        the defaults.
    snapshot_time_s
        Time of the map snapshot; default the first ping at which a target in the
        corridor is within 21 m, else the recorded run's first takeover, else the first
        takeover of any setting.
    corridor_half_width_m
        Of the false-alarm corridor; default the log's scenario configuration's, else 10 m.
    progress
        Called as ``progress(done, total)`` with ping-steps done over all settings.
    planner
        Keep the path planner: give every ping the waypoint and line the recorded run's
        mission guidance gave (:func:`planner_waypoints`). Default ``False``: purely
        reactive, as the paper's post-processing.

    Returns
    -------
    ReplayResult

    Raises
    ------
    InputError
        No settings, a log without pings, or (``planner``) a log without a mission or
        positions.
    ConfigError
        A setting's override is unknown or invalid.

    Examples
    --------
    >>> import numpy as np
    >>> from fewbeam.io import Navigation, Provenance, RunLog
    >>> from fewbeam.sonar import SonarGeometry
    >>> g = SonarGeometry.paper_9beam()
    >>> rng = np.random.default_rng(0)
    >>> t = np.arange(30) * 0.1
    >>> lv = 60 + 10 * np.log10(rng.standard_exponential((30, 9, 219)))
    >>> log = RunLog(g, t, Navigation(t, speed_mps=np.full(30, 1.5)),
    ...              Provenance("0", "doc", "2025-01-01T00:00:00+00:00"), level_db=lv)
    >>> res = replay_log(log, [ReplaySetting(4.0), ReplaySetting(10.0)])
    >>> [r.metrics["takeover_fraction"] for r in res.results]
    [0.0, 0.0]
    """
    settings = tuple(settings)
    if not settings:
        raise InputError("replay_log needs at least one setting")
    if log.n_pings == 0:
        raise InputError("replay_log: the log has no pings")
    base = recorded_config(log, base_config)
    configs = [avoider_config(base, s) for s in settings]
    truth = truth_view(log, corridor_half_width_m)
    snap = _snapshot_index(log, truth, snapshot_time_s)
    levels = log.levels_db()
    navs = _nav_states(log)
    waypoints: list[Waypoint | None] = planner_waypoints(log) if planner else [None] * log.n_pings
    total = len(settings) * log.n_pings
    passes = [_Pass(log, s, c) for s, c in zip(settings, configs, strict=True)]
    done = 0
    for p in passes:
        for i in range(log.n_pings):
            ping = Ping(float(log.ping_time_s[i]), levels[i])
            p.step(i, ping, navs[i], waypoints[i], truth, snap)
            done += 1
            if progress is not None and (done % 200 == 0 or done == total):
                progress(done, total)
    results = [p.result(truth) for p in passes]
    if snap is None:
        firsts = [
            int(np.argmax(r.avoidance.takeover)) for r in results if r.avoidance.takeover.any()
        ]
        if firsts:
            snap = min(firsts)
            results = [_with_snapshot(log, r, navs, waypoints, levels, snap) for r in results]
    return ReplayResult(
        log=log,
        results=tuple(results),
        snapshot_index=snap,
        truth=truth,
        recorded_metrics=recorded_metrics(log, truth),
    )


def _with_snapshot(
    log: RunLog,
    result: SettingResult,
    navs: list[NavState | None],
    waypoints: list[Waypoint | None],
    levels: FloatArray,
    snap: int,
) -> SettingResult:
    """Re-run a setting up to ``snap`` (the avoider is deterministic) to take its map."""
    av = Avoider(log.geometry, result.config)
    for i in range(snap + 1):
        av.step(Ping(float(log.ping_time_s[i]), levels[i]), navs[i], waypoints[i])
    occ = {k: v.copy() for k, v in av.occupancy().items()}
    return dataclasses.replace(result, snapshot=occ)
