"""Line-of-sight waypoint guidance (Fossen 2021, Ch. 12)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fewbeam.avoider import Waypoint
from fewbeam.errors import ConfigError, InputError
from fewbeam.vehicle._mission import Mission, check_waypoints
from fewbeam.vehicle._state import Setpoints, VehicleState, check_positive

__all__ = ["GuidanceOutput", "LOSGuidance", "avoider_waypoint", "desired_pitch_to", "heading_to"]


def _point(value: npt.ArrayLike, name: str) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be a finite NED position of shape (3,), got {value!r}")
    return float(arr[0]), float(arr[1]), float(arr[2])


def heading_to(position_ned_m: npt.ArrayLike, waypoint_ned_m: npt.ArrayLike) -> float:
    """Heading (rad, clockwise from north, in ``(-pi, pi]``) from a position to a waypoint.

    ``ψ_w = atan2(E_w − E, N_w − N)``; 0 when the two coincide horizontally.

    Raises
    ------
    InputError
        A point is not a finite array of shape ``(3,)``.

    Examples
    --------
    >>> round(heading_to([0, 0, 0], [0, 10, 0]), 6)
    1.570796
    """
    x, y, _ = _point(position_ned_m, "position_ned_m")
    xw, yw, _ = _point(waypoint_ned_m, "waypoint_ned_m")
    return math.atan2(yw - y, xw - x)


def desired_pitch_to(position_ned_m: npt.ArrayLike, waypoint_ned_m: npt.ArrayLike) -> float:
    """Pitch (rad, nose up positive) of the line from a position to a waypoint.

    ``θ_w = atan2(−(D_w − D), horizontal distance)``: positive when the waypoint is
    shallower. The avoider's waypoint cost uses this with :func:`heading_to`.

    Raises
    ------
    InputError
        A point is not a finite array of shape ``(3,)``.

    Examples
    --------
    >>> round(desired_pitch_to([0, 0, 10], [10, 0, 0]), 6)
    0.785398
    """
    x, y, z = _point(position_ned_m, "position_ned_m")
    xw, yw, zw = _point(waypoint_ned_m, "waypoint_ned_m")
    return math.atan2(-(zw - z), math.hypot(xw - x, yw - y))


@dataclass(frozen=True)
class GuidanceOutput:
    """What :meth:`LOSGuidance.update` returns.

    Parameters
    ----------
    heading_rad
        Desired heading (rad), in ``(-pi, pi]``.
    depth_m
        Desired depth (m).
    waypoint_index
        Index of the active waypoint (the last one once finished).
    cross_track_m
        Cross-track error ``e`` of the active segment (m, positive to starboard of the path).
    finished
        Whether the last waypoint has been reached.
    track_heading_rad
        Heading ``π_p`` of the active segment (rad), the line the guidance steers back to.
    """

    heading_rad: float
    depth_m: float
    waypoint_index: int
    cross_track_m: float
    finished: bool
    track_heading_rad: float = 0.0


class LOSGuidance:
    """Lookahead-based line-of-sight guidance along straight segments between waypoints.

    For the active segment from ``p_(k-1)`` to ``p_k`` (the first segment starts where the
    vehicle is at the first update) with path angle ``π_p = atan2(ΔE, ΔN)``, the
    along-track and cross-track errors are

    ``s = (N − N_(k-1)) cos π_p + (E − E_(k-1)) sin π_p``,
    ``e = −(N − N_(k-1)) sin π_p + (E − E_(k-1)) cos π_p``,

    and the desired heading is ``ψ_d = π_p − atan(e / Δ)`` with the lookahead distance Δ
    (Fossen 2021, Ch. 12, lookahead-based steering; Breivik & Fossen 2009). The desired
    depth is the segment's depth interpolated at ``s + Δ`` (clamped to the segment), so a
    depth change is flown as a ramp. The active waypoint advances when its horizontal
    distance drops below the acceptance radius, or when ``s`` reaches the segment length
    (the vehicle has passed the normal through the waypoint). ``finished`` becomes true
    when the last waypoint is reached; the guidance then holds the last segment's line.

    Parameters
    ----------
    waypoints
        NED waypoints (m), shape ``(n, 3)``.
    speed_mps
        Speed put in the set-points (m/s, > 0).
    lookahead_m
        Lookahead distance Δ (m, > 0); larger is smoother and slower to converge.
    acceptance_radius_m
        Horizontal acceptance radius (m, > 0).

    Raises
    ------
    ConfigError
        Bad waypoints or a non-positive speed, lookahead or radius.

    Examples
    --------
    >>> g = LOSGuidance([[100, 0, 10]], speed_mps=1.5, lookahead_m=10.0)
    >>> out = g.update([0.0, 0.0, 10.0])
    >>> round(out.heading_rad, 4), out.finished
    (0.0, False)
    >>> out = g.update([50.0, 10.0, 10.0])
    >>> round(out.heading_rad, 4)
    -0.7854
    """

    def __init__(
        self,
        waypoints: npt.ArrayLike,
        *,
        speed_mps: float,
        lookahead_m: float = 10.0,
        acceptance_radius_m: float = 5.0,
    ) -> None:
        where = "LOSGuidance"
        self.waypoints = check_waypoints(waypoints, where)
        self.speed_mps = check_positive(speed_mps, "speed_mps", where)
        self.lookahead_m = check_positive(lookahead_m, "lookahead_m", where)
        self.acceptance_radius_m = check_positive(acceptance_radius_m, "acceptance_radius_m", where)
        self._index = 0
        self._start: tuple[float, float, float] | None = None
        self._finished = False

    @classmethod
    def from_mission(cls, mission: Mission, *, lookahead_m: float = 10.0) -> LOSGuidance:
        """Guidance for a :class:`Mission` (its waypoints, speed and acceptance radius)."""
        if not isinstance(mission, Mission):
            raise ConfigError(f"LOSGuidance: mission must be Mission, got {type(mission).__name__}")
        return cls(
            mission.waypoints,
            speed_mps=mission.speed_mps,
            lookahead_m=lookahead_m,
            acceptance_radius_m=mission.acceptance_radius_m,
        )

    @property
    def active_index(self) -> int:
        """Index of the active waypoint."""
        return self._index

    @property
    def active_waypoint(self) -> npt.NDArray[np.float64]:
        """The active waypoint (NED m), shape ``(3,)``."""
        out: npt.NDArray[np.float64] = self.waypoints[self._index]
        return out

    @property
    def finished(self) -> bool:
        """Whether the last waypoint has been reached."""
        return self._finished

    def _segment_start(self) -> tuple[float, float, float]:
        if self._index == 0:
            assert self._start is not None
            return self._start
        w = self.waypoints[self._index - 1]
        return float(w[0]), float(w[1]), float(w[2])

    def update(self, position_ned_m: npt.ArrayLike) -> GuidanceOutput:
        """Advance the active waypoint if reached and return the LOS set-points.

        Parameters
        ----------
        position_ned_m
            Vehicle position (m, NED), shape ``(3,)``.

        Raises
        ------
        InputError
            The position is not a finite array of shape ``(3,)``.
        """
        x, y, z = _point(position_ned_m, "position_ned_m")
        if self._start is None:
            self._start = (x, y, z)
        n = self.waypoints.shape[0]
        while True:
            x0, y0, z0 = self._segment_start()
            x1, y1, z1 = (float(c) for c in self.waypoints[self._index])
            length = math.hypot(x1 - x0, y1 - y0)
            pi_p = math.atan2(y1 - y0, x1 - x0) if length > 0.0 else 0.0
            cp, sp = math.cos(pi_p), math.sin(pi_p)
            s = (x - x0) * cp + (y - y0) * sp
            e = -(x - x0) * sp + (y - y0) * cp
            if self._finished:
                break
            reached = math.hypot(x1 - x, y1 - y) <= self.acceptance_radius_m or s >= length
            if not reached:
                break
            if self._index == n - 1:
                self._finished = True
                break
            self._index += 1
        heading = pi_p - math.atan(e / self.lookahead_m)
        heading = math.atan2(math.sin(heading), math.cos(heading))
        frac = min(max((s + self.lookahead_m) / length, 0.0), 1.0) if length > 0.0 else 1.0
        depth = z0 + frac * (z1 - z0)
        return GuidanceOutput(
            heading_rad=heading,
            depth_m=depth,
            waypoint_index=self._index,
            cross_track_m=e,
            finished=self._finished,
            track_heading_rad=pi_p,
        )

    def setpoints(self, state: VehicleState) -> Setpoints:
        """LOS set-points for ``state`` (updating the active waypoint)."""
        if not isinstance(state, VehicleState):
            raise InputError(f"setpoints: state must be VehicleState, got {type(state).__name__}")
        out = self.update(state.position_ned_m)
        return Setpoints(heading_rad=out.heading_rad, depth_m=out.depth_m, speed_mps=self.speed_mps)


def avoider_waypoint(
    guidance: LOSGuidance, track: GuidanceOutput, position_ned_m: npt.ArrayLike
) -> Waypoint:
    """The avoider's view of the helm's plan at a position, ``track = guidance.update(...)``.

    The direction to the active waypoint, the line the guidance follows, the vehicle's
    offset from it, the look-ahead and the depth error: the closed loop's and the replay's
    ``a⁰`` (:class:`fewbeam.avoider.Waypoint`).
    """
    p = np.asarray(position_ned_m, dtype=np.float64)
    active = guidance.active_waypoint
    return Waypoint(
        heading_to(p, active),
        desired_pitch_to(p, active),
        track_heading_rad=track.track_heading_rad,
        cross_track_m=track.cross_track_m,
        lookahead_m=guidance.lookahead_m,
        depth_error_m=track.depth_m - float(p[2]),
    )
