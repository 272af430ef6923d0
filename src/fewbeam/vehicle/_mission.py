"""Missions: waypoint lists and the lawnmower (boustrophedon) pattern."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from fewbeam.checks import INTEGER, integer, is_finite_real
from fewbeam.errors import ConfigError
from fewbeam.vehicle._state import check_positive

__all__ = ["Mission", "check_waypoints", "lawnmower"]

FloatArray = npt.NDArray[np.float64]


def check_waypoints(waypoints: object, where: str) -> FloatArray:
    """Validate and copy waypoints: a finite, read-only float array of shape ``(n, 3)``, n >= 1."""
    try:
        arr = np.array(waypoints, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: waypoints must be a numeric (n, 3) array") from None
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 1:
        raise ConfigError(
            f"{where}: waypoints must have shape (n, 3) with n >= 1 (north, east, down m), "
            f"got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        bad = int(np.argwhere(~np.isfinite(arr))[0, 0])
        raise ConfigError(f"{where}: waypoint {bad} is not finite: {arr[bad].tolist()}")
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class Mission:
    """A waypoint mission.

    Parameters
    ----------
    waypoints
        Waypoints in NED (m), shape ``(n, 3)``, visited in order; the third column is depth.
    speed_mps
        Commanded speed through the water (m/s, > 0).
    acceptance_radius_m
        A waypoint counts as reached within this horizontal distance (m, > 0).

    Raises
    ------
    ConfigError
        Waypoints of the wrong shape or not finite; a speed or radius that is not positive.

    Examples
    --------
    >>> m = Mission(lawnmower([0, 0, 0], 0.0, 50.0, 20.0, 2, 10.0), 1.5, 5.0)
    >>> m.waypoints.shape
    (4, 3)
    """

    waypoints: FloatArray
    speed_mps: float
    acceptance_radius_m: float = 5.0

    def __post_init__(self) -> None:
        where = "Mission"
        object.__setattr__(self, "waypoints", check_waypoints(self.waypoints, where))
        object.__setattr__(self, "speed_mps", check_positive(self.speed_mps, "speed_mps", where))
        object.__setattr__(
            self,
            "acceptance_radius_m",
            check_positive(self.acceptance_radius_m, "acceptance_radius_m", where),
        )


def lawnmower(
    origin_ned_m: npt.ArrayLike,
    heading_rad: float,
    leg_length_m: float,
    leg_spacing_m: float,
    n_legs: int,
    depth_m: float,
    first_turn: Literal["starboard", "port"] = "starboard",
) -> FloatArray:
    """Waypoints of a lawnmower (boustrophedon) survey.

    Leg 0 starts at the origin and runs ``leg_length_m`` along ``heading_rad``; each next
    leg is offset by ``leg_spacing_m`` to the side of the first turn and runs the opposite
    way. Each leg contributes its start and end point.

    Parameters
    ----------
    origin_ned_m
        Start of the first leg (m, NED); only north and east are used.
    heading_rad
        Direction of the first leg (rad, clockwise from north).
    leg_length_m, leg_spacing_m
        Length of each leg and distance between neighbouring legs (m, > 0).
    n_legs
        Number of legs (>= 1).
    depth_m
        Depth of every waypoint (m).
    first_turn
        ``"starboard"`` (legs stack to the right of the first leg) or ``"port"``.

    Returns
    -------
    numpy.ndarray
        Waypoints, shape ``(2 n_legs, 3)``.

    Raises
    ------
    ConfigError
        A length, spacing or count out of range, or an unknown ``first_turn``.

    Examples
    --------
    >>> lawnmower([0, 0, 0], 0.0, 100.0, 20.0, 2, 10.0).round(9).tolist()
    [[0.0, 0.0, 10.0], [100.0, 0.0, 10.0], [100.0, 20.0, 10.0], [0.0, 20.0, 10.0]]
    """
    where = "lawnmower"
    origin = np.array(origin_ned_m, dtype=np.float64)
    if origin.shape not in ((2,), (3,)) or not np.all(np.isfinite(origin)):
        raise ConfigError(f"{where}: origin_ned_m must be finite with 2 or 3 elements")
    length = check_positive(leg_length_m, "leg_length_m", where)
    spacing = check_positive(leg_spacing_m, "leg_spacing_m", where)
    integer(n_legs, "n_legs", where, low=1, error=ConfigError, kinds=INTEGER)
    if first_turn not in ("starboard", "port"):
        raise ConfigError(f"{where}: first_turn must be 'starboard' or 'port', got {first_turn!r}")
    if not (is_finite_real(depth_m) and is_finite_real(heading_rad)):
        raise ConfigError(f"{where}: heading_rad and depth_m must be finite")
    depth, psi = float(depth_m), float(heading_rad)
    side = 1.0 if first_turn == "starboard" else -1.0
    fwd = np.array([math.cos(psi), math.sin(psi)])
    right = side * np.array([-math.sin(psi), math.cos(psi)])
    out = np.empty((2 * int(n_legs), 3))
    for leg in range(int(n_legs)):
        start = origin[:2] + leg * spacing * right
        end = start + length * fwd
        if leg % 2 == 1:
            start, end = end, start
        out[2 * leg, :2] = start
        out[2 * leg + 1, :2] = end
    out[:, 2] = depth
    return out
