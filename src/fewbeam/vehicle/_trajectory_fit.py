"""The decision's trajectory model, derived from a vehicle model or fitted to a record.

The avoider predicts each action with :class:`fewbeam.decision.TrajectoryModel`: a
first-order yaw-rate response ``r(t) = r_c (1 − e^{−t/τ_ψ})`` for a turn, a first-order
pitch response towards ``θ_c`` for a climb, both rates capped at ``U / R_min``, and normal
spreads on the commands and the speed. Here those numbers are read off what the vehicle
actually does when the :class:`AvoidanceHelm` holds an action:

- the turn from ``right`` (``left`` is its mirror image), fitted on the *course* (the
  direction of travel, heading plus sideslip, which is what moves the vehicle through the
  map's cells): for each ``τ_ψ`` the least-squares ``r_c`` of
  ``χ(t) = r_c (t − τ_ψ (1 − e^{−t/τ_ψ})) + r_0 τ_ψ (1 − e^{−t/τ_ψ})`` is closed form
  (``r_0`` the course rate at the start, zero from steady flight), and ``τ_ψ`` minimises
  the squared course error over the horizon;
- the climb from ``up`` (``down`` is its mirror image), fitted on the flight-path angle
  γ with the model's own rate-capped recursion, by least squares on ``(θ_c, τ_θ)``;
- ``R_min = U / max(r_c, q_max)``, with ``q_max`` the largest flight-path rate of the
  climb: the model caps both rates with ``R_min``, so it must not slow either response
  the vehicle flies (the horizontal turning radius ``U / r_c`` is usually the larger);
- the spreads: the vehicle's process noise (the std of the commands fitted to seeded
  repeats, the RMS of the heading- and depth-keeping errors of ``straight``, the RMS of the
  speed factor) combined in quadrature with the change of the commands for a ±``speed_rel_std``
  change of speed, and ``speed_rel_std`` itself for the speed.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Hashable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fewbeam.checks import integer
from fewbeam.decision import TrajectoryModel
from fewbeam.errors import InputError
from fewbeam.vehicle._autopilot import Remus100Vehicle
from fewbeam.vehicle._helm import AvoidanceHelm
from fewbeam.vehicle._kinematic import KinematicVehicle
from fewbeam.vehicle._response_fit import Segment, fit_pitch, fit_yaw, peak_rate_rps, pitch_command
from fewbeam.vehicle._state import Vehicle
from fewbeam.vehicle._step_response import (
    StepResponse,
    check_number,
    check_timing,
    fresh_vehicle,
    helm_from_key,
    helm_key,
    simulate_responses,
    vehicle_is_noisy,
    vehicle_key,
)

__all__ = ["DEFAULT_SPEED_REL_STD", "trajectory_model_from_vehicle"]

FloatArray = npt.NDArray[np.float64]

#: Relative speed uncertainty that is not in a vehicle model (currents, trim, navigation):
#: the decision's default ``speed_rel_std``.
DEFAULT_SPEED_REL_STD = 0.05


def trajectory_model_from_vehicle(
    vehicle: Vehicle,
    speed_mps: float,
    helm: AvoidanceHelm | None = None,
    *,
    rng: np.random.Generator | None = None,
    horizon_s: float = 12.0,
    speed_rel_std: float = DEFAULT_SPEED_REL_STD,
    n_repeats: int = 8,
    settle_s: float = 10.0,
    dynamics_step_s: float = 0.02,
    control_interval_s: float = 0.1,
) -> TrajectoryModel:
    """The decision's trajectory model of a vehicle, from its own step responses.

    The vehicle (a fresh copy of its model, with its own autopilot) settles in straight
    flight at ``speed_mps``; then the helm holds ``right``, ``up`` and (for a noisy model)
    ``straight`` for ``horizon_s``, and the model's parameters are fitted to what it flew
    (see the module documentation and ``docs/vehicle.md``). ``left`` and ``down`` are taken
    as the mirror images (the decision's ensemble makes them so).

    Results are cached on the vehicle model's parameters and every argument (the
    generator through the seeds drawn from it), so building many runs of one vehicle
    and speed simulates once. A model other than :class:`KinematicVehicle` and
    :class:`Remus100Vehicle` is copied and not cached.

    Parameters
    ----------
    vehicle
        The vehicle model (never stepped itself).
    speed_mps
        The mission's speed (m/s, > 0).
    helm
        How actions become set-points (default :class:`AvoidanceHelm`).
    rng
        Generator for the process-noise repeats; required when the vehicle has process
        noise, unused otherwise. ``n_repeats`` seeds are drawn from it.
    horizon_s
        How long each action is held: the decision's horizon (s).
    speed_rel_std
        Relative speed uncertainty not in the vehicle model, in [0, 1): the responses are
        also flown at ``(1 ± speed_rel_std) speed_mps`` and the derived ``speed_rel_std``
        is this value and the model's own speed noise in quadrature.
    n_repeats
        Seeded repeats of a noisy vehicle (>= 2).
    settle_s, dynamics_step_s, control_interval_s
        Straight flight before each action; the vehicle's step and the helm's interval
        (the scenario's ``dynamics_step_s`` and ``ping_interval_s``) (s).

    Returns
    -------
    TrajectoryModel

    Raises
    ------
    InputError
        A bad argument, a noisy vehicle without ``rng``, or a vehicle that does not turn
        to starboard under ``right`` or climb under ``up``.

    Examples
    --------
    >>> m = trajectory_model_from_vehicle(KinematicVehicle(), 1.5)
    >>> round(math.degrees(m.turn_rate_rps), 2), round(m.yaw_tau_s, 2)
    (5.95, 0.99)
    """
    where = "trajectory_model_from_vehicle"
    if not isinstance(vehicle, Vehicle):
        raise InputError(f"{where}: vehicle must implement Vehicle, got {type(vehicle).__name__}")
    speed = check_number(speed_mps, "speed_mps", where)
    if helm is None:
        helm = AvoidanceHelm()
    if not isinstance(helm, AvoidanceHelm):
        raise InputError(f"{where}: helm must be an AvoidanceHelm, got {type(helm).__name__}")
    timing = check_timing(horizon_s, settle_s, dynamics_step_s, control_interval_s)[:4]
    delta = check_number(speed_rel_std, "speed_rel_std", where, allow_zero=True)
    if delta >= 1.0:
        raise InputError(f"{where}: speed_rel_std must be < 1, got {delta!r}")
    integer(n_repeats, "n_repeats", where, low=2)
    if rng is not None and not isinstance(rng, np.random.Generator):
        raise InputError(f"{where}: rng must be a numpy Generator, got {type(rng).__name__}")
    key = vehicle_key(vehicle)
    seeds: tuple[int, ...] = ()
    if vehicle_is_noisy(vehicle):
        if rng is not None:
            seeds = tuple(int(s) for s in rng.integers(0, 2**63, size=n_repeats))
        elif key is not None:
            raise InputError(f"{where}: the vehicle has process noise, so rng must be a Generator")
    args = (speed, helm_key(helm), delta, *timing, seeds)
    if key is None:
        return _derive(vehicle, *args)
    return _derive_cached(key, *args)


def _vehicle_from_key(key: Hashable) -> Vehicle:
    assert isinstance(key, tuple)
    if key[0] == "kinematic":
        return KinematicVehicle(key[1])
    return Remus100Vehicle(key[1], key[2])


@functools.lru_cache(maxsize=256)
def _derive_cached(
    key: Hashable,
    speed: float,
    helm: tuple[float, ...],
    delta: float,
    horizon: float,
    settle: float,
    dt: float,
    ctrl: float,
    seeds: tuple[int, ...],
) -> TrajectoryModel:
    return _derive(_vehicle_from_key(key), speed, helm, delta, horizon, settle, dt, ctrl, seeds)


def _derive(
    vehicle: Vehicle,
    speed: float,
    helm_k: tuple[float, ...],
    delta: float,
    horizon: float,
    settle: float,
    dt: float,
    ctrl: float,
    seeds: tuple[int, ...],
) -> TrajectoryModel:
    helm = helm_from_key(helm_k)
    known = vehicle_key(vehicle) is not None

    def fly(u: float, actions: tuple[str, ...], seed: int | None) -> dict[str, StepResponse]:
        veh = fresh_vehicle(vehicle, noise=seed is not None or not known)
        return simulate_responses(
            veh,
            u,
            actions,
            helm,
            horizon_s=horizon,
            settle_s=settle,
            dynamics_step_s=dt,
            control_interval_s=ctrl,
            seed=seed,
        )

    nominal_seed = None if known or not seeds else seeds[0]
    nominal = fly(speed, ("right", "up"), nominal_seed)
    r_c, tau_yaw, theta_c, tau_pitch, cap = _fit_nominal(nominal, speed)
    u_flown = float(nominal["right"].surge_mps[0])
    var_r = var_th = var_u = 0.0
    if delta > 0.0:
        dr, dth = _speed_variances(fly, speed, delta, nominal_seed, tau_yaw, tau_pitch, cap)
        var_r += dr
        var_th += dth
        var_u += delta**2
    hold_r = hold_th = 0.0
    if len(seeds) >= 2:
        noise = _noise_spreads(fly, speed, seeds, tau_yaw, tau_pitch, cap, u_flown)
        var_r += noise.var_rate
        var_th += noise.var_pitch
        var_u += noise.var_speed
        hold_r, hold_th = noise.hold_rate_rps, noise.hold_pitch_rad
    authority: dict[str, float] = {}
    if isinstance(vehicle, KinematicVehicle):
        authority = {
            "min_control_speed_mps": 0.0,
            "full_control_speed_mps": vehicle.params.min_control_speed_mps,
        }
    return TrajectoryModel(
        turn_rate_rps=r_c,
        turn_rate_std_rps=math.sqrt(var_r),
        pitch_rad=theta_c,
        pitch_std_rad=math.sqrt(var_th),
        hold_yaw_rate_std_rps=hold_r,
        hold_pitch_std_rad=hold_th,
        yaw_tau_s=tau_yaw,
        pitch_tau_s=tau_pitch,
        speed_rel_std=min(math.sqrt(var_u), 0.99),
        min_turn_radius_m=u_flown / cap,
        **authority,
    )


#: Flies a fresh copy of the vehicle: ``(speed, actions, seed) -> {action: response}``.
_Fly = Callable[[float, tuple[str, ...], int | None], dict[str, StepResponse]]


def _fit_nominal(
    nominal: dict[str, StepResponse], speed: float
) -> tuple[float, float, float, float, float]:
    """``(r_c, τ_ψ, θ_c, τ_θ, cap)`` fitted to the nominal ``right`` and ``up`` responses."""
    turn, climb = _turn_segment(nominal["right"]), _climb_segment(nominal["up"])
    r_c, tau_yaw, _, _ = fit_yaw([turn])
    if r_c <= 0.0:
        raise InputError(
            "trajectory_model_from_vehicle: the vehicle did not turn to starboard under "
            f"'right' at {speed:g} m/s (fitted course rate {math.degrees(r_c):.3g} deg/s)"
        )
    cap = max(r_c, peak_rate_rps([climb]))
    theta_c, tau_pitch, _, _ = fit_pitch([climb], cap)
    if theta_c <= 0.0:
        raise InputError(
            f"trajectory_model_from_vehicle: the vehicle did not climb under 'up' at {speed:g} m/s"
        )
    return r_c, tau_yaw, theta_c, tau_pitch, cap


def _speed_variances(
    fly: _Fly,
    speed: float,
    delta: float,
    seed: int | None,
    tau_yaw: float,
    tau_pitch: float,
    cap: float,
) -> tuple[float, float]:
    """Variances of the turn rate and the climb angle for a ±``delta`` change of speed."""
    rates, pitches = [], []
    for f in (1.0 - delta, 1.0 + delta):
        resp = fly(speed * f, ("right", "up"), seed)
        rates.append(fit_yaw([_turn_segment(resp["right"])], tau_yaw)[0])
        pitches.append(fit_pitch([_climb_segment(resp["up"])], cap * f, tau_pitch)[0])
    return (0.5 * (rates[1] - rates[0])) ** 2, (0.5 * (pitches[1] - pitches[0])) ** 2


@dataclass(frozen=True)
class _NoiseSpreads:
    """What the vehicle's process noise does to the fitted commands, over seeded repeats."""

    var_rate: float  # of the turn rate ((rad/s)²)
    var_pitch: float  # of the climb angle (rad²)
    var_speed: float  # of the speed factor
    hold_rate_rps: float  # RMS heading-keeping rate of `straight`
    hold_pitch_rad: float  # RMS depth-keeping climb angle of `straight`


def _noise_spreads(
    fly: _Fly,
    speed: float,
    seeds: tuple[int, ...],
    tau_yaw: float,
    tau_pitch: float,
    cap: float,
    u_flown: float,
) -> _NoiseSpreads:
    """The commands fitted to one ``straight``, ``right`` and ``up`` per seed, and spreads."""
    runs = [fly(speed, ("straight", "right", "up"), s) for s in seeds]
    r_i = [fit_yaw([_turn_segment(r["right"])], tau_yaw)[0] for r in runs]
    th_i = [fit_pitch([_climb_segment(r["up"])], cap, tau_pitch)[0] for r in runs]
    hr_i = [fit_yaw([_turn_segment(r["straight"])], tau_yaw)[0] for r in runs]
    hth_i = [pitch_command([_climb_segment(r["straight"])], tau_pitch, cap) for r in runs]
    f_i = np.array([r["straight"].mean_speed_mps / u_flown for r in runs])
    return _NoiseSpreads(
        var_rate=float(np.var(r_i, ddof=1)),
        var_pitch=float(np.var(th_i, ddof=1)),
        var_speed=float(np.mean((f_i - 1.0) ** 2)),
        hold_rate_rps=float(np.sqrt(np.mean(np.square(hr_i)))),
        hold_pitch_rad=float(np.sqrt(np.mean(np.square(hth_i)))),
    )


def _turn_segment(r: StepResponse) -> Segment:
    return Segment(r.t_s, r.course_rad)


def _climb_segment(r: StepResponse) -> Segment:
    return Segment(r.t_s, r.flight_path_rad)
