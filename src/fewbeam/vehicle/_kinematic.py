"""A fast kinematic vehicle: first-order yaw-rate, pitch and speed responses."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fewbeam.errors import ConfigError, InputError
from fewbeam.vehicle._state import (
    Setpoints,
    VehicleState,
    check_dt_s,
    check_positive,
    wrap_angle_rad,
)

__all__ = ["KinematicParams", "KinematicVehicle"]


@dataclass(frozen=True)
class KinematicParams:
    """Parameters of :class:`KinematicVehicle` (defaults: a small torpedo AUV at ~1.5 m/s).

    Parameters
    ----------
    heading_gain_per_s
        Heading autopilot gain K_ψ: commanded yaw rate per rad of heading error (1/s).
    tau_yaw_s
        Time constant of the yaw-rate response (s). With ``K_ψ τ_r <= 1/4`` the linear
        heading loop ``τ_r ψ'' + ψ' = K_ψ (ψ_d − ψ)`` does not overshoot.
    max_yaw_rate_rps
        Limit of the commanded yaw rate (rad/s); the minimum turning radius at speed U is
        ``U / max_yaw_rate_rps`` (10 m at 1.5 m/s with the default).
    depth_gain_rad_per_m
        Depth autopilot gain K_z: commanded pitch per metre of depth error (rad/m).
    max_pitch_rad
        Limit of the commanded pitch (rad).
    tau_pitch_s
        Time constant of the pitch response (s).
    tau_speed_s
        Time constant of the speed response (s).
    max_speed_mps
        Largest speed the vehicle reaches (m/s); set-points above it are clipped.
    min_control_speed_mps
        Below this speed the control surfaces lose authority: the commanded yaw rate and
        pitch are scaled by ``U / min_control_speed_mps``.
    yaw_rate_noise_rps, pitch_noise_rad, speed_noise_mps
        Stationary standard deviations of the process noise on yaw rate, pitch and speed
        (Ornstein–Uhlenbeck processes with the matching time constants). Zero: deterministic.
    max_substep_s
        Largest internal integration step (s).

    Raises
    ------
    ConfigError
        A value is not finite or out of range.

    Examples
    --------
    >>> p = KinematicParams()
    >>> round(1.5 / p.max_yaw_rate_rps, 1)
    10.0
    """

    heading_gain_per_s: float = 0.2
    tau_yaw_s: float = 1.0
    max_yaw_rate_rps: float = 0.15
    depth_gain_rad_per_m: float = 0.1
    max_pitch_rad: float = math.radians(20.0)
    tau_pitch_s: float = 1.0
    tau_speed_s: float = 5.0
    max_speed_mps: float = 2.5
    min_control_speed_mps: float = 0.5
    yaw_rate_noise_rps: float = 0.0
    pitch_noise_rad: float = 0.0
    speed_noise_mps: float = 0.0
    max_substep_s: float = 0.02

    def __post_init__(self) -> None:
        where = "KinematicParams"
        for name in (
            "heading_gain_per_s",
            "tau_yaw_s",
            "max_yaw_rate_rps",
            "depth_gain_rad_per_m",
            "max_pitch_rad",
            "tau_pitch_s",
            "tau_speed_s",
            "max_speed_mps",
            "min_control_speed_mps",
            "max_substep_s",
        ):
            object.__setattr__(self, name, check_positive(getattr(self, name), name, where))
        for name in ("yaw_rate_noise_rps", "pitch_noise_rad", "speed_noise_mps"):
            value = check_positive(getattr(self, name), name, where, allow_zero=True)
            object.__setattr__(self, name, value)
        if self.max_pitch_rad >= math.pi / 2.0:
            raise ConfigError(f"{where}: max_pitch_rad must be < pi/2, got {self.max_pitch_rad!r}")

    def min_turning_radius_m(self, speed_mps: float) -> float:
        """Smallest turning radius at ``speed_mps``: ``U / (r_max a(U))`` (m; inf at rest).

        Examples
        --------
        >>> KinematicParams().min_turning_radius_m(1.5)
        10.0
        """
        u = float(speed_mps)
        authority = min(1.0, max(u, 0.0) / self.min_control_speed_mps)
        if authority == 0.0:
            return math.inf
        return u / (self.max_yaw_rate_rps * authority)

    @property
    def noisy(self) -> bool:
        """Whether any process noise is configured."""
        return (self.yaw_rate_noise_rps + self.pitch_noise_rad + self.speed_noise_mps) > 0.0


class KinematicVehicle:
    """Kinematic AUV with first-order yaw-rate, pitch and speed responses.

    The heading autopilot commands a yaw rate ``r_c = sat(K_ψ·ssa(ψ_d − ψ), ±r_max·a(U))``,
    the depth autopilot a pitch ``θ_c = sat(−K_z (z_d − z), ±θ_max)·a(U)`` (or the set-point's
    pitch), and the speed follows ``U_d`` clipped to ``[0, U_max]``; each responds as a
    first-order lag ``x' = (x_c − x)/τ``, integrated exactly over each sub-step. The
    authority ``a(U) = min(1, U/U_min)`` models the loss of control at low speed. The
    pose follows the kinematics ``ẋ = U cos θ cos ψ``, ``ẏ = U cos θ sin ψ``,
    ``ż = −U sin θ`` (Fossen 2021, Ch. 2, with no sway, heave or roll), integrated
    along the exact arc for the sub-step's mean turn rate.

    The model is stateless: the yaw rate, pitch and speed are read from the state
    (``rates_body_rps[2]``, ``euler_rad[1]``, ``velocity_body_mps[0]``).

    Parameters
    ----------
    params
        The model parameters.

    Examples
    --------
    >>> veh = KinematicVehicle(KinematicParams())
    >>> s = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    >>> s = veh.step(s, Setpoints(heading_rad=0.0, depth_m=10.0, speed_mps=1.5), 1.0)
    >>> s.position_ned_m.round(6).tolist()
    [1.5, 0.0, 10.0]
    """

    def __init__(self, params: KinematicParams | None = None) -> None:
        if params is None:
            params = KinematicParams()
        if not isinstance(params, KinematicParams):
            raise ConfigError(
                f"KinematicVehicle: params must be KinematicParams, got {type(params).__name__}"
            )
        self.params = params

    def step(
        self,
        state: VehicleState,
        setpoints: Setpoints,
        dt_s: float,
        rng: np.random.Generator | None = None,
    ) -> VehicleState:
        """Advance ``state`` by ``dt_s`` under ``setpoints``.

        Parameters
        ----------
        state
            Current state.
        setpoints
            Heading, depth (or pitch) and speed to steer for.
        dt_s
            Time step (s, > 0); integrated in sub-steps of at most ``params.max_substep_s``.
        rng
            Generator for the process noise; required when any noise is configured,
            ignored otherwise.

        Returns
        -------
        VehicleState
            The state at ``state.t_s + dt_s``.

        Raises
        ------
        InputError
            ``dt_s`` is not a positive finite number, the arguments have the wrong type, or
            noise is configured and ``rng`` is missing.
        """
        dt = check_dt_s(dt_s)
        if not isinstance(state, VehicleState):
            raise InputError(f"step: state must be VehicleState, got {type(state).__name__}")
        if not isinstance(setpoints, Setpoints):
            raise InputError(f"step: setpoints must be Setpoints, got {type(setpoints).__name__}")
        p = self.params
        if p.noisy and not isinstance(rng, np.random.Generator):
            raise InputError("step: process noise is configured, so rng must be a Generator")
        n_sub = max(1, math.ceil(dt / p.max_substep_s - 1e-9))
        h = dt / n_sub
        a_r = math.exp(-h / p.tau_yaw_s)
        a_t = math.exp(-h / p.tau_pitch_s)
        a_u = math.exp(-h / p.tau_speed_s)
        g_r = p.yaw_rate_noise_rps * math.sqrt(1.0 - a_r * a_r)
        g_t = p.pitch_noise_rad * math.sqrt(1.0 - a_t * a_t)
        g_u = p.speed_noise_mps * math.sqrt(1.0 - a_u * a_u)
        x, y, z = (float(c) for c in state.position_ned_m)
        theta = float(state.euler_rad[1])
        psi = float(state.euler_rad[2])
        u = float(state.velocity_body_mps[0])
        r = float(state.rates_body_rps[2])
        q = float(state.rates_body_rps[1])
        u_d = min(setpoints.speed_mps, p.max_speed_mps)
        noise = rng.standard_normal((n_sub, 3)) if p.noisy and rng is not None else None
        for k in range(n_sub):
            authority = min(1.0, max(u, 0.0) / p.min_control_speed_mps)
            r_max = p.max_yaw_rate_rps * authority
            r_c = p.heading_gain_per_s * wrap_angle_rad(setpoints.heading_rad - psi)
            r_c = min(max(r_c, -r_max), r_max)
            if setpoints.pitch_rad is not None:
                theta_c = setpoints.pitch_rad
            else:
                theta_c = -p.depth_gain_rad_per_m * (setpoints.depth_m - z)
            theta_max = p.max_pitch_rad * authority
            theta_c = min(max(theta_c, -theta_max), theta_max)
            r_new = r_c + (r - r_c) * a_r
            theta_new = theta_c + (theta - theta_c) * a_t
            u_new = u_d + (u - u_d) * a_u
            if noise is not None:
                r_new += g_r * noise[k, 0]
                theta_new += g_t * noise[k, 1]
                u_new += g_u * noise[k, 2]
            theta_new = min(max(theta_new, -0.49 * math.pi), 0.49 * math.pi)
            dpsi = 0.5 * (r + r_new) * h
            dtheta = theta_new - theta
            dist = 0.5 * (u + u_new) * h
            psi_mid = psi + 0.5 * dpsi
            theta_mid = theta + 0.5 * dtheta
            half = 0.5 * dpsi
            chord = math.sin(half) / half if abs(half) > 1e-9 else 1.0
            horizontal = dist * math.cos(theta_mid) * chord
            x += horizontal * math.cos(psi_mid)
            y += horizontal * math.sin(psi_mid)
            z -= dist * math.sin(theta_mid)
            q = dtheta / h
            psi += dpsi
            theta = theta_new
            r = r_new
            u = u_new
        return VehicleState(
            t_s=state.t_s + dt,
            position_ned_m=np.array([x, y, z]),
            euler_rad=np.array([0.0, theta, wrap_angle_rad(psi)]),
            velocity_body_mps=np.array([u, 0.0, 0.0]),
            rates_body_rps=np.array([0.0, q, r]),
        )
