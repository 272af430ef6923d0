"""How an avoidance action becomes autopilot set-points, and how control returns."""

from __future__ import annotations

import math

from fewbeam.errors import ConfigError, InputError
from fewbeam.vehicle._state import Setpoints, VehicleState, check_positive, wrap_angle_rad

__all__ = ["ACTIONS", "AvoidanceHelm"]

ACTIONS = ("straight", "left", "right", "up", "down")


class AvoidanceHelm:
    """Turns the avoider's action into set-points while it has control.

    The rule (documented in ``docs/vehicle.md``):

    - ``left`` / ``right``: heading set-point ``ψ ∓ Δψ`` relative to the *current* heading,
      so a held action is a sustained turn at the autopilot's rate limit (this is what the
      avoider's "turn" trajectories model); depth held at its value when the action began.
    - ``up`` / ``down``: depth set-point ``z ∓ Δz`` relative to the *current* depth (a
      sustained climb or dive while held), bounded by ``min_depth_m`` above, and below by
      ``max_depth_m`` and by ``min_altitude_m`` above the bottom when the altitude is given;
      heading held at its value when the action began.
    - ``straight`` during a takeover: heading and depth held at their values when the
      action began.
    - Speed: always the mission's.
    - Release (``takeover`` false): the mission's set-points pass through unchanged. The
      LOS guidance kept running, so the vehicle steers back to the mission line smoothly,
      limited by the autopilot's turn rate and pitch limit.

    Parameters
    ----------
    heading_offset_rad
        Δψ (rad, in ``(0, pi)``), default 30°.
    depth_offset_m
        Δz (m, > 0), default 3 m.
    min_depth_m
        Shallowest depth set-point an ``up`` may give (m, >= 0), default 1 m.
    min_altitude_m
        Smallest altitude above the bottom a ``down`` may aim for (m, >= 0), default 3 m.
    max_depth_m
        Deepest depth set-point a ``down`` may give (m), default unlimited.

    Raises
    ------
    ConfigError
        A value out of range.

    Examples
    --------
    >>> helm = AvoidanceHelm()
    >>> s = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    >>> mission = Setpoints(heading_rad=0.0, depth_m=10.0, speed_mps=1.5)
    >>> round(math.degrees(helm.setpoints(mission, s, "left", True).heading_rad), 1)
    -30.0
    >>> helm.setpoints(mission, s, "up", True).depth_m
    7.0
    >>> helm.setpoints(mission, s, "left", False) == mission
    True
    """

    def __init__(
        self,
        *,
        heading_offset_rad: float = math.radians(30.0),
        depth_offset_m: float = 3.0,
        min_depth_m: float = 1.0,
        min_altitude_m: float = 3.0,
        max_depth_m: float = math.inf,
    ) -> None:
        where = "AvoidanceHelm"
        self.heading_offset_rad = check_positive(heading_offset_rad, "heading_offset_rad", where)
        if self.heading_offset_rad >= math.pi:
            raise ConfigError(f"{where}: heading_offset_rad must be < pi, got {heading_offset_rad}")
        self.depth_offset_m = check_positive(depth_offset_m, "depth_offset_m", where)
        self.min_depth_m = check_positive(min_depth_m, "min_depth_m", where, allow_zero=True)
        self.min_altitude_m = check_positive(
            min_altitude_m, "min_altitude_m", where, allow_zero=True
        )
        if not isinstance(max_depth_m, int | float) or not max_depth_m > self.min_depth_m:
            raise ConfigError(f"{where}: max_depth_m must be > min_depth_m, got {max_depth_m!r}")
        self.max_depth_m = float(max_depth_m)
        self._action: str | None = None
        self._hold_heading_rad = 0.0
        self._hold_depth_m = 0.0

    @property
    def active_action(self) -> str | None:
        """The action being held, or ``None`` when the mission has control."""
        return self._action

    def reset(self) -> None:
        """Forget any held action (the mission has control)."""
        self._action = None

    def setpoints(
        self,
        mission_setpoints: Setpoints,
        state: VehicleState,
        action: str,
        takeover: bool,
        *,
        altitude_m: float | None = None,
    ) -> Setpoints:
        """Set-points for this control step.

        Parameters
        ----------
        mission_setpoints
            What the mission's guidance asks for now.
        state
            The vehicle's current state.
        action
            The avoider's action: one of ``straight, left, right, up, down``.
        takeover
            Whether the avoider has control.
        altitude_m
            Height above the bottom (m), if known; bounds ``down``.

        Returns
        -------
        Setpoints

        Raises
        ------
        InputError
            An unknown action or arguments of the wrong type.
        """
        if action not in ACTIONS:
            raise InputError(f"AvoidanceHelm: action must be one of {ACTIONS}, got {action!r}")
        if not isinstance(mission_setpoints, Setpoints) or not isinstance(state, VehicleState):
            raise InputError("AvoidanceHelm: expected Setpoints and VehicleState arguments")
        if not takeover:
            self._action = None
            return mission_setpoints
        psi = state.heading_rad
        z = state.depth_m
        if action != self._action:
            self._action = action
            self._hold_heading_rad = wrap_angle_rad(psi)
            self._hold_depth_m = z
        heading = self._hold_heading_rad
        depth = self._hold_depth_m
        if action == "left":
            heading = wrap_angle_rad(psi - self.heading_offset_rad)
        elif action == "right":
            heading = wrap_angle_rad(psi + self.heading_offset_rad)
        elif action == "up":
            depth = max(z - self.depth_offset_m, self.min_depth_m)
        elif action == "down":
            deepest = self.max_depth_m
            if altitude_m is not None:
                deepest = min(deepest, z + float(altitude_m) - self.min_altitude_m)
            depth = min(z + self.depth_offset_m, deepest)
        return Setpoints(heading_rad=heading, depth_m=depth, speed_mps=mission_setpoints.speed_mps)
