"""The decision's trajectory model fitted to the actions a vehicle held in a record."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
import numpy.typing as npt

from fewbeam.decision import TrajectoryModel
from fewbeam.errors import InputError
from fewbeam.vehicle._response_fit import (
    MAX_PITCH_RAD,
    Segment,
    fit_pitch,
    fit_yaw,
    peak_rate_rps,
    pitch_command,
)
from fewbeam.vehicle._state import wrap_angle_rad
from fewbeam.vehicle._step_response import check_number

__all__ = ["TrajectoryFit", "fit_held_manoeuvres", "held_segments"]

FloatArray = npt.NDArray[np.float64]

_TURNS = {"right": 1.0, "left": -1.0}
_CLIMBS = {"up": 1.0, "down": -1.0}


@dataclass(frozen=True, eq=False)
class TrajectoryFit:
    """A trajectory model fitted to a record, with where each number came from.

    Attributes
    ----------
    model
        The fitted model.
    notes
        For each :class:`~fewbeam.decision.TrajectoryModel` field, how it was obtained
        (fitted from what, or the default and why).
    n_turns, n_climbs, n_holds
        Held ``left``/``right``, ``up``/``down`` and ``straight`` segments used.
    turn_s, climb_s, hold_s
        Their total durations (s).
    course_rms_rad, flight_path_rms_rad
        RMS error of the fitted course and flight-path angle over the segments (rad;
        NaN when there was nothing to fit).
    """

    model: TrajectoryModel
    notes: Mapping[str, str] = field(default_factory=dict)
    n_turns: int = 0
    n_climbs: int = 0
    n_holds: int = 0
    turn_s: float = 0.0
    climb_s: float = 0.0
    hold_s: float = 0.0
    course_rms_rad: float = math.nan
    flight_path_rms_rad: float = math.nan


def _column(name: str, value: npt.ArrayLike | None, n: int) -> FloatArray:
    if value is None:
        return np.full(n, np.nan)
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (n,):
        raise InputError(f"fit_held_manoeuvres: {name} must have shape ({n},), got {arr.shape}")
    return arr


def held_segments(
    action: Sequence[str], takeover: npt.ArrayLike, t_s: FloatArray, min_duration_s: float
) -> list[tuple[str, int, int]]:
    """``(action, first, last)`` sample indices of every action held during a takeover.

    A segment runs from the sample where the action began to the first sample after it
    (the state the last held interval led to), and lasts at least ``min_duration_s``.
    """
    tk = np.asarray(takeover, dtype=bool)
    n = len(action)
    out = []
    i = 0
    while i < n:
        if not tk[i]:
            i += 1
            continue
        j = i
        while j < n and tk[j] and action[j] == action[i]:
            j += 1
        last = min(j, n - 1)
        if t_s[last] - t_s[i] >= min_duration_s - 1e-9:
            out.append((action[i], i, last))
        i = j
    return out


def fit_held_manoeuvres(
    t_s: npt.ArrayLike,
    heading_rad: npt.ArrayLike,
    pitch_rad: npt.ArrayLike,
    speed_mps: npt.ArrayLike,
    action: Sequence[str],
    takeover: npt.ArrayLike,
    *,
    sway_mps: npt.ArrayLike | None = None,
    heave_mps: npt.ArrayLike | None = None,
    yaw_rate_rps: npt.ArrayLike | None = None,
    min_duration_s: float = 2.0,
    max_start_rate_rps: float = math.radians(2.0),
    max_start_pitch_rad: float = math.radians(5.0),
    source: str = "the record",
) -> TrajectoryFit:
    """Fit the decision's trajectory model to the actions a vehicle held in a record.

    Every run of one action held while the avoider had control, lasting at least
    ``min_duration_s`` and starting from steady flight, is a segment: ``left``/``right``
    turns (mirrored onto ``right``), ``up``/``down`` climbs (onto ``up``), and ``straight``
    holds. Steady means a course rate (for turns and holds) and a climb rate (for climbs
    and holds) of at most ``max_start_rate_rps`` and a climb angle of at most
    ``max_start_pitch_rad`` (climbs and holds) at the start: the model's first-order lags
    have no state for the fins, the sideslip or the autopilot's integrators, and an
    action that follows another manoeuvre starts from all of them. Turns are fitted on the
    course ``ψ + atan2(v, u)`` from each segment's initial course rate (the yaw rate);
    climbs on the flight-path angle ``θ − atan2(w, u)``; both pooled over the segments
    (the same fits as :func:`trajectory_model_from_vehicle`). The spreads are the sample
    standard deviations of the per-segment commands (two segments or more), the RMS
    heading- and depth-keeping rates of the ``straight`` holds and the relative standard
    deviation of the speed over all held samples. What the record cannot give keeps the
    :class:`~fewbeam.decision.TrajectoryModel` default, and the notes say so.

    Parameters
    ----------
    t_s
        Sample times, one per decision (s), shape ``(n,)``, increasing.
    heading_rad, pitch_rad
        Heading ψ and pitch θ at each sample (rad), ``(n,)``.
    speed_mps
        Surge u through the water (m/s), ``(n,)``.
    action, takeover
        The commanded action and whether the avoider had control at each sample.
    sway_mps, heave_mps
        Sway v and heave w (m/s), ``(n,)``, for the sideslip and the angle of attack;
        missing or NaN: taken as zero.
    yaw_rate_rps
        Yaw rate r (rad/s), ``(n,)``, for the course rate at the start of a turn; missing or
        NaN: the course's difference over the sample before the start (0 at the first).
    min_duration_s
        Shortest segment used (s).
    max_start_rate_rps, max_start_pitch_rad
        Steady flight at a segment's start (rad/s, rad).
    source
        What the record is (a file name), for messages and notes.

    Returns
    -------
    TrajectoryFit

    Raises
    ------
    InputError
        Arrays of different lengths, or no held turn and no held climb to fit from (the
        message names the source and what is missing).

    Examples
    --------
    >>> t = np.arange(61) * 0.1
    >>> r = np.radians(6.0) * (t - (1 - np.exp(-t)))
    >>> fit = fit_held_manoeuvres(t, r, 0 * t, 1.5 + 0 * t, ["right"] * 61, [True] * 61)
    >>> round(math.degrees(fit.model.turn_rate_rps), 2), round(fit.model.yaw_tau_s, 2)
    (6.0, 1.0)
    """
    where = "fit_held_manoeuvres"
    flight, acts, tk = _flight(
        t_s, heading_rad, pitch_rad, speed_mps, action, takeover, sway_mps, heave_mps, yaw_rate_rps
    )
    min_s = check_number(min_duration_s, "min_duration_s", where)
    max_rate = check_number(max_start_rate_rps, "max_start_rate_rps", where)
    max_pitch = check_number(max_start_pitch_rad, "max_start_pitch_rad", where)
    held = held_segments(acts, tk, flight.t_s, min_s)
    segments = _sort_held(held, flight, max_rate, max_pitch)
    if not segments.turns and not segments.climbs:
        raise _no_manoeuvre_error(source, len(held), segments, min_s, max_rate, max_pitch)
    return _fit_segments(segments, source)


@dataclass(frozen=True)
class _Flight:
    """What the fit reads of a record, per sample: time, course χ, flight-path angle γ, ..."""

    t_s: FloatArray
    course_rad: FloatArray  # ψ + atan2(v, u)
    flight_path_rad: FloatArray  # θ − atan2(w, u)
    speed_mps: FloatArray  # u
    yaw_rate_rps: FloatArray  # r, NaN where missing


def _flight(
    t_s: npt.ArrayLike,
    heading_rad: npt.ArrayLike,
    pitch_rad: npt.ArrayLike,
    speed_mps: npt.ArrayLike,
    action: Sequence[str],
    takeover: npt.ArrayLike,
    sway_mps: npt.ArrayLike | None,
    heave_mps: npt.ArrayLike | None,
    yaw_rate_rps: npt.ArrayLike | None,
) -> tuple[_Flight, tuple[str, ...], npt.NDArray[np.bool_]]:
    """The record's flight, actions and takeover flags, checked (:func:`fit_held_manoeuvres`)."""
    where = "fit_held_manoeuvres"
    t = np.asarray(t_s, dtype=np.float64)
    if t.ndim != 1 or t.size == 0 or not np.isfinite(t).all() or np.any(np.diff(t) <= 0):
        raise InputError(f"{where}: t_s must be a non-empty, finite, increasing 1-D array")
    n = t.size
    psi = _column("heading_rad", heading_rad, n)
    theta = _column("pitch_rad", pitch_rad, n)
    u = _column("speed_mps", speed_mps, n)
    v = np.nan_to_num(_column("sway_mps", sway_mps, n))
    w = np.nan_to_num(_column("heave_mps", heave_mps, n))
    r = _column("yaw_rate_rps", yaw_rate_rps, n)
    acts = tuple(str(a) for a in action)
    tk = np.asarray(takeover, dtype=bool)
    if len(acts) != n or tk.shape != (n,):
        raise InputError(f"{where}: action and takeover must have {n} entries, like t_s")
    u_safe = np.where(u > 0.0, u, np.nan)
    course = psi + np.arctan2(v, u_safe)
    gamma = theta - np.arctan2(w, u_safe)
    return _Flight(t, course, gamma, u, r), acts, tk


@dataclass
class _HeldSegments:
    """The held segments by kind (mirrored onto ``right`` and ``up``), and those left out."""

    turns: list[Segment] = field(default_factory=list)
    climbs: list[Segment] = field(default_factory=list)
    holds: list[tuple[Segment, Segment]] = field(default_factory=list)
    speeds: list[FloatArray] = field(default_factory=list)
    n_missing: int = 0  # with missing navigation
    n_unsteady: int = 0  # starting in another manoeuvre


def _start_rates(flight: _Flight, i: int) -> tuple[float, float]:
    """Course and flight-path rates at sample ``i`` (the yaw rate, else backward differences)."""
    course, gamma, t = flight.course_rad, flight.flight_path_rad, flight.t_s
    back = i > 0 and math.isfinite(course[i - 1]) and math.isfinite(gamma[i - 1])
    dt_back = float(t[i] - t[i - 1]) if i > 0 else 1.0
    if math.isfinite(flight.yaw_rate_rps[i]):
        rate0 = float(flight.yaw_rate_rps[i])
    else:
        rate0 = float(wrap_angle_rad(course[i] - course[i - 1]) / dt_back) if back else 0.0
    climb0 = float(gamma[i] - gamma[i - 1]) / dt_back if back else 0.0
    return rate0, climb0


def _sort_held(
    held: Sequence[tuple[str, int, int]], flight: _Flight, max_rate: float, max_pitch: float
) -> _HeldSegments:
    """Each held turn, climb and ``straight`` that starts from steady flight, as a segment."""
    out = _HeldSegments()
    course, gamma, t = flight.course_rad, flight.flight_path_rad, flight.t_s
    for name, i, j in held:
        sl = slice(i, j + 1)
        if name not in _TURNS and name not in _CLIMBS and name != "straight":
            continue
        if not (np.isfinite(course[sl]).all() and np.isfinite(gamma[sl]).all()):
            out.n_missing += 1
            continue
        tt = t[sl] - t[i]
        chi = np.unwrap(course[sl]) - course[i]
        gam = gamma[sl] - gamma[i]
        rate0, climb0 = _start_rates(flight, i)
        # The model starts from steady flight (a first-order lag has no other state), so
        # a segment that starts in the middle of another manoeuvre is left out.
        turn_steady = abs(rate0) <= max_rate
        climb_steady = abs(climb0) <= max_rate and abs(float(gamma[i])) <= max_pitch
        if name in _TURNS and turn_steady:
            sign = _TURNS[name]
            out.turns.append(Segment(tt, sign * chi, sign * rate0))
        elif name in _CLIMBS and climb_steady:
            out.climbs.append(Segment(tt, _CLIMBS[name] * gam))
        elif name == "straight" and turn_steady and climb_steady:
            out.holds.append((Segment(tt, chi, rate0), Segment(tt, gam)))
        else:
            out.n_unsteady += 1
            continue
        out.speeds.append(flight.speed_mps[sl])
    return out


def _no_manoeuvre_error(
    source: str,
    n_held: int,
    segments: _HeldSegments,
    min_s: float,
    max_rate: float,
    max_pitch: float,
) -> InputError:
    """The error for a record with no turn and no climb to fit: what it had instead."""
    found = [f"{n_held} action(s) held at least {min_s:g} s"]
    if segments.holds:
        found.append(f"{len(segments.holds)} of them 'straight'")
    if segments.n_unsteady:
        found.append(
            f"{segments.n_unsteady} starting in another manoeuvre (rate above "
            f"{math.degrees(max_rate):g} deg/s or climb angle above "
            f"{math.degrees(max_pitch):g} deg)"
        )
    if segments.n_missing:
        found.append(f"{segments.n_missing} with missing navigation")
    return InputError(
        f"{source}: no held manoeuvre to fit a trajectory model from: needs a 'left' or "
        f"'right' turn, or an 'up' or 'down' climb, held at least {min_s:g} s from "
        f"steady flight while the avoider had control; found {', '.join(found)}"
    )


@dataclass
class _Fitted:
    """The model fields one kind of segment gave: values, how each was obtained, the RMS.

    ``problem`` says why segments there were did not identify the model (``None`` when
    they did, or when there were none).
    """

    values: dict[str, float] = field(default_factory=dict)
    notes: dict[str, str] = field(default_factory=dict)
    fitted: bool = False
    rms_rad: float = math.nan
    problem: str | None = None

    def spread(self, per: FloatArray, name: str, what: str) -> None:
        """The sample std of the per-segment commands ``per``, from two segments or more."""
        if len(per) >= 2:
            self.values[name] = float(np.std(per, ddof=1))
            self.notes[name] = f"std of {len(per)} {what} segments"
        else:
            self.notes[name] = f"default: one {what} segment gives no spread"

    def default(self, names: Sequence[str], why: str) -> None:
        """Leave ``names`` at the model's defaults, saying why."""
        for name in names:
            self.notes[name] = f"default: {why}"


def _duration_s(segments: Sequence[Segment]) -> float:
    """The segments' total duration (s)."""
    return float(sum(s.t_s[-1] for s in segments))


def _unidentified(segments: Sequence[Segment], tau: float, command: float, what: str) -> str | None:
    """Why a fitted lag and command are not identified by the segments, or ``None``."""
    longest = max(float(s.t_s[-1]) for s in segments)
    if tau > 0.5 * longest or not 0.0 < command < MAX_PITCH_RAD * 0.999:
        return f"{what}: fitted lag {tau:.3g} s for a longest segment of {longest:.3g} s"
    return None


def _fit_response(
    segments: Sequence[Segment],
    fit: Callable[[], tuple[float, float, FloatArray, float]],
    size: Callable[[float], float],
    keys: tuple[str, str, str],
    kind: str,
    source: str,
) -> _Fitted:
    """The size, lag and size spread (``keys``, in that order) of one kind of manoeuvre.

    ``fit()`` fits the (mirrored) ``segments``: ``(size, lag, size per segment, RMS)``;
    ``size(fitted)`` is the size the identifiability check takes.
    """
    out = _Fitted()
    size_key, lag_key, spread_key = keys
    if segments:
        fitted, lag, per_segment, rms = fit()
        out.problem = _unidentified(segments, lag, size(fitted), f"{kind}s")
        if out.problem is None:
            out.fitted, out.rms_rad = True, rms
            out.values[size_key], out.values[lag_key] = fitted, lag
            what = f"{len(segments)} {kind} segment(s), {_duration_s(segments):.1f} s"
            out.notes[size_key] = out.notes[lag_key] = f"fitted to {what}"
            out.spread(per_segment, spread_key, kind)
            return out
    why = f"{kind}s too short to fit" if segments else f"no held {kind} in {source}"
    out.default(keys, why)
    return out


def _fit_turns(turns: Sequence[Segment], source: str) -> _Fitted:
    """The turn rate, yaw lag and turn-rate spread, from the (mirrored) turns."""
    keys = ("turn_rate_rps", "yaw_tau_s", "turn_rate_std_rps")
    return _fit_response(turns, lambda: fit_yaw(turns), lambda r: min(r, 1.0), keys, "turn", source)


def _fit_climbs(climbs: Sequence[Segment], cap: float, source: str) -> _Fitted:
    """The climb angle, pitch lag and climb-angle spread, from the (mirrored) climbs."""
    keys = ("pitch_rad", "pitch_tau_s", "pitch_std_rad")
    return _fit_response(
        climbs, lambda: fit_pitch(climbs, cap), lambda th: th, keys, "climb", source
    )


def _fit_holds(
    holds: Sequence[tuple[Segment, Segment]], tau_y: float, tau_p: float, cap: float, source: str
) -> _Fitted:
    """The heading- and depth-keeping spreads: RMS commands of the ``straight`` holds."""
    out = _Fitted()
    names = ("hold_yaw_rate_std_rps", "hold_pitch_std_rad")
    if not holds:
        out.default(names, f"no held 'straight' in {source}")
        return out
    hr = [fit_yaw([c], tau_y)[0] for c, _ in holds]
    hth = [pitch_command([g], tau_p, cap) for _, g in holds]
    out.values[names[0]] = float(np.sqrt(np.mean(np.square(hr))))
    out.values[names[1]] = float(np.sqrt(np.mean(np.square(hth))))
    out.notes[names[0]] = out.notes[names[1]] = f"RMS of {len(holds)} held 'straight' segment(s)"
    return out


def _fit_segments(segments: _HeldSegments, source: str) -> TrajectoryFit:
    """The model from the sorted segments: turns, then the rate cap, climbs, holds, speed."""
    turns, climbs, holds = segments.turns, segments.climbs, segments.holds
    speeds = np.concatenate(segments.speeds)
    default = TrajectoryModel()
    turn = _fit_turns(turns, source)
    r_c = turn.values.get("turn_rate_rps", default.turn_rate_rps)
    tau_y = turn.values.get("yaw_tau_s", default.yaw_tau_s)
    u_mean = float(np.nanmean(speeds))
    cap = max(r_c, peak_rate_rps(climbs))
    radius = _Fitted(
        {"min_turn_radius_m": u_mean / cap},
        {"min_turn_radius_m": f"mean speed {u_mean:.3g} m/s / the larger of turn and climb rates"},
    )
    climb = _fit_climbs(climbs, cap, source)
    if not turn.fitted and not climb.fitted:
        problems = [p for p in (turn.problem, climb.problem) if p is not None]
        raise InputError(
            f"{source}: the held manoeuvres are too short to fit a trajectory model from "
            f"({'; '.join(problems)}): a first-order lag needs a segment at least twice "
            "as long as the lag"
        )
    tau_p = climb.values.get("pitch_tau_s", default.pitch_tau_s)
    hold = _fit_holds(holds, tau_y, tau_p, cap, source)
    speed = _Fitted(
        {"speed_rel_std": min(float(np.nanstd(speeds) / u_mean), 0.99)},
        {"speed_rel_std": f"relative std of the speed over {speeds.size} held samples"},
    )
    speed.default(
        ("min_control_speed_mps", "full_control_speed_mps"), "not identifiable at one speed"
    )
    parts = (turn, radius, climb, hold, speed)
    return TrajectoryFit(
        model=TrajectoryModel(**{k: v for p in parts for k, v in p.values.items()}),
        notes=MappingProxyType({k: v for p in parts for k, v in p.notes.items()}),
        n_turns=len(turns),
        n_climbs=len(climbs),
        n_holds=len(holds),
        turn_s=_duration_s(turns),
        climb_s=_duration_s(climbs),
        hold_s=_duration_s([c for c, _ in holds]),
        course_rms_rad=turn.rms_rad,
        flight_path_rms_rad=climb.rms_rad,
    )
