"""Heading, depth/pitch and speed autopilots for the REMUS 100 model."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fewbeam.errors import ConfigError, InputError
from fewbeam.vehicle._remus import Remus100
from fewbeam.vehicle._remus_params import Remus100Controls, Remus100Params
from fewbeam.vehicle._state import (
    Setpoints,
    VehicleState,
    check_dt_s,
    check_positive,
    wrap_angle_rad,
)

__all__ = ["Remus100Autopilot", "Remus100AutopilotGains", "Remus100Vehicle"]


@dataclass(frozen=True)
class Remus100AutopilotGains:
    """Gains of :class:`Remus100Autopilot` for the default :class:`Remus100Params`.

    Tuned on the model's parameters before issue 13 and kept for the release's: they meet
    the same heading and depth step-response targets (``docs/vehicle.md``).

    Parameters
    ----------
    heading_kp, heading_ki, heading_kd
        Heading PID on the rudder: ``δ_r = Kp e_ψ + Ki ∫e_ψ − Kd r`` (rad/rad, rad/(rad s),
        rad/(rad/s)), with ``e_ψ = ssa(ψ_d − ψ)``.
    depth_kp, depth_ki
        Outer depth loop: ``θ_d = −(Kp e_z + Ki ∫e_z)``, ``e_z = z_d − z`` (rad/m, rad/(m s)).
    max_pitch_rad
        Limit of the pitch command (rad).
    pitch_kp, pitch_ki, pitch_kd
        Inner pitch PID on the stern planes: ``δ_s = Kp e_θ + Ki ∫e_θ − Kd q``.
    speed_kp, speed_ki
        Speed PI around the trim map: ``n = n_trim(U_d) + Kp e_U + Ki ∫e_U`` (rpm/(m/s),
        rpm/m).
    integral_limit
        Anti-windup: bound of each integral term's contribution (in the output's unit as a
        fraction of its saturation: rudder, stern plane, pitch, rpm).

    Raises
    ------
    ConfigError
        A gain is negative or not finite.
    """

    heading_kp: float = 1.5
    heading_ki: float = 0.02
    heading_kd: float = 3.0
    depth_kp: float = 0.12
    depth_ki: float = 0.002
    max_pitch_rad: float = math.radians(20.0)
    pitch_kp: float = 2.0
    pitch_ki: float = 0.1
    pitch_kd: float = 1.5
    speed_kp: float = 200.0
    speed_ki: float = 20.0
    integral_limit: float = 0.3

    def __post_init__(self) -> None:
        where = "Remus100AutopilotGains"
        for name in self.__dataclass_fields__:
            value = check_positive(getattr(self, name), name, where, allow_zero=True)
            object.__setattr__(self, name, value)
        if not 0.0 < self.max_pitch_rad < math.pi / 2.0:
            raise ConfigError(f"{where}: max_pitch_rad must lie in (0, pi/2)")


class Remus100Autopilot:
    """Turns :class:`Setpoints` into REMUS 100 controls: heading, depth/pitch and speed loops.

    - Heading: PID on the smallest signed heading error with rate damping (Fossen 2021,
      Ch. 15, PID heading autopilots); positive rudder turns to starboard.
    - Depth: cascade (Fossen 2021, Ch. 15, depth autopilot): PI on depth → pitch command
      (limited to ``max_pitch_rad``), PID on pitch with rate damping → stern plane; a
      set-point's ``pitch_rad`` bypasses the outer loop.
    - Speed: feed-forward from the model's trim map ``n_trim(U_d)`` plus PI on speed.

    Integrators are frozen while their output is saturated (anti-windup) and bounded.

    Parameters
    ----------
    model
        The vehicle model (for the limits and the trim map).
    gains
        The gains.

    Examples
    --------
    >>> ap = Remus100Autopilot(Remus100())
    >>> s = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    >>> c = ap.controls(s, Setpoints(heading_rad=0.1, depth_m=10.0, speed_mps=1.5), 0.02)
    >>> c.rudder_rad > 0.0
    True
    """

    def __init__(self, model: Remus100, gains: Remus100AutopilotGains | None = None) -> None:
        if not isinstance(model, Remus100):
            raise ConfigError(f"Remus100Autopilot: model must be Remus100, got {type(model)}")
        if gains is None:
            gains = Remus100AutopilotGains()
        if not isinstance(gains, Remus100AutopilotGains):
            raise ConfigError("Remus100Autopilot: gains must be Remus100AutopilotGains")
        self.model = model
        self.gains = gains
        self.reset()

    def reset(self) -> None:
        """Zero the integrators."""
        self._i_psi = 0.0
        self._i_z = 0.0
        self._i_theta = 0.0
        self._i_u = 0.0
        self._trim_cache: tuple[float, float] = (-1.0, 0.0)

    def _trim(self, speed: float) -> float:
        if self._trim_cache[0] != speed:
            self._trim_cache = (speed, self.model.trim_rpm(speed))
        return self._trim_cache[1]

    def _compute(
        self,
        z: float,
        theta: float,
        psi: float,
        u: float,
        q: float,
        r: float,
        sp: Setpoints,
        dt: float,
    ) -> tuple[float, float, float]:
        g = self.gains
        prm: Remus100Params = self.model.params
        fin = prm.max_fin_rad
        lim = g.integral_limit
        # heading
        e_psi = wrap_angle_rad(sp.heading_rad - psi)
        d_r = g.heading_kp * e_psi + self._i_psi - g.heading_kd * r
        if abs(d_r) < fin:
            self._i_psi = _clip(self._i_psi + g.heading_ki * e_psi * dt, lim * fin)
        d_r = _clip(d_r, fin)
        # depth -> pitch
        if sp.pitch_rad is not None:
            theta_d = _clip(sp.pitch_rad, g.max_pitch_rad)
        else:
            e_z = sp.depth_m - z
            theta_d = -(g.depth_kp * e_z + self._i_z)
            if abs(theta_d) < g.max_pitch_rad:
                self._i_z = _clip(self._i_z + g.depth_ki * e_z * dt, lim * g.max_pitch_rad)
            theta_d = _clip(theta_d, g.max_pitch_rad)
        e_theta = theta_d - theta
        d_s = g.pitch_kp * e_theta + self._i_theta - g.pitch_kd * q
        if abs(d_s) < fin:
            self._i_theta = _clip(self._i_theta + g.pitch_ki * e_theta * dt, lim * fin)
        d_s = _clip(d_s, fin)
        # speed
        e_u = sp.speed_mps - u
        n = self._trim(sp.speed_mps) + g.speed_kp * e_u + self._i_u
        if 0.0 < n < prm.max_rpm:
            self._i_u = _clip(self._i_u + g.speed_ki * e_u * dt, lim * prm.max_rpm)
        n = min(max(n, 0.0), prm.max_rpm)
        return d_r, d_s, n

    def controls(self, state: VehicleState, setpoints: Setpoints, dt_s: float) -> Remus100Controls:
        """Controls for ``state``; advances the integrators by ``dt_s``.

        Raises
        ------
        InputError
            Bad argument types or ``dt_s``.
        """
        dt = check_dt_s(dt_s)
        if not isinstance(state, VehicleState) or not isinstance(setpoints, Setpoints):
            raise InputError("controls: expected a VehicleState and Setpoints")
        d_r, d_s, n = self._compute(
            state.depth_m,
            state.pitch_rad,
            state.heading_rad,
            float(state.velocity_body_mps[0]),
            float(state.rates_body_rps[1]),
            float(state.rates_body_rps[2]),
            setpoints,
            dt,
        )
        return Remus100Controls(d_r, d_s, n)


def _clip(x: float, limit: float) -> float:
    return min(max(x, -limit), limit)


class Remus100Vehicle:
    """REMUS 100 model driven by its autopilots: a :class:`Vehicle` like the kinematic one.

    The autopilot runs at every internal step of the model (``params.internal_step_s``).

    Parameters
    ----------
    params
        Model parameters.
    gains
        Autopilot gains.

    Examples
    --------
    >>> veh = Remus100Vehicle()
    >>> s = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    >>> s = veh.step(s, Setpoints(heading_rad=0.0, depth_m=10.0, speed_mps=1.5), 2.0)
    >>> round(float(s.position_ned_m[0]), 1)
    3.0
    """

    def __init__(
        self,
        params: Remus100Params | None = None,
        gains: Remus100AutopilotGains | None = None,
    ) -> None:
        self.model = Remus100(params)
        self.autopilot = Remus100Autopilot(self.model, gains)

    def reset(self) -> None:
        """Forget the actuator state and the autopilot integrators."""
        self.model.reset()
        self.autopilot.reset()

    def step(
        self,
        state: VehicleState,
        setpoints: Setpoints,
        dt_s: float,
        rng: np.random.Generator | None = None,
    ) -> VehicleState:
        """Advance ``state`` by ``dt_s`` under ``setpoints`` (``rng`` is unused: no noise).

        Raises
        ------
        InputError
            Bad argument types or ``dt_s``, or a diverged integration.
        """
        dt = check_dt_s(dt_s)
        if not isinstance(state, VehicleState):
            raise InputError(f"step: state must be VehicleState, got {type(state).__name__}")
        if not isinstance(setpoints, Setpoints):
            raise InputError(f"step: setpoints must be Setpoints, got {type(setpoints).__name__}")
        model = self.model
        n_sub = max(1, math.ceil(dt / model.params.internal_step_s - 1e-9))
        h = dt / n_sub
        y = model._pack(state)
        cmd = np.empty(3)
        for _ in range(n_sub):
            cmd[:] = self.autopilot._compute(
                float(y[2]),
                float(y[4]),
                float(y[5]),
                float(y[6]),
                float(y[10]),
                float(y[11]),
                setpoints,
                h,
            )
            y = model._rk4(y, cmd, h)
        return model._unpack(y, state.t_s + dt)
