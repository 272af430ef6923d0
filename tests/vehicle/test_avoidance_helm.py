"""AvoidanceHelm: offsets held during a takeover, bounds, and the return to the mission."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fewbeam.errors import ConfigError, InputError
from fewbeam.vehicle import (
    ACTIONS,
    AvoidanceHelm,
    KinematicVehicle,
    LOSGuidance,
    Setpoints,
    VehicleState,
)

MISSION = Setpoints(heading_rad=0.2, depth_m=12.0, speed_mps=1.4)


def _state(heading: float = 1.0, depth: float = 10.0) -> VehicleState:
    return VehicleState.initial([0, 0, depth], heading, 1.5)


def test_release_passes_the_mission_through() -> None:
    helm = AvoidanceHelm()
    for action in ACTIONS:
        assert helm.setpoints(MISSION, _state(), action, False) is MISSION
    assert helm.active_action is None


@pytest.mark.parametrize(("action", "sign"), [("left", -1.0), ("right", 1.0)])
def test_turns_offset_the_current_heading(action: str, sign: float) -> None:
    helm = AvoidanceHelm(heading_offset_rad=math.radians(25.0))
    sp = helm.setpoints(MISSION, _state(heading=1.0), action, True)
    assert sp.heading_rad == pytest.approx(1.0 + sign * math.radians(25.0))
    assert sp.depth_m == 10.0  # depth at the start of the action, not the mission's
    assert sp.speed_mps == MISSION.speed_mps
    # held: relative to the current heading at every step, so a held action keeps turning
    later = helm.setpoints(MISSION, _state(heading=0.5, depth=11.0), action, True)
    assert later.heading_rad == pytest.approx(0.5 + sign * math.radians(25.0))
    assert later.depth_m == 10.0


def test_turn_offset_wraps() -> None:
    helm = AvoidanceHelm()
    sp = helm.setpoints(MISSION, _state(heading=math.pi - 0.1), "right", True)
    assert -math.pi <= sp.heading_rad < math.pi
    assert sp.heading_rad == pytest.approx(-math.pi - 0.1 + math.radians(30.0))


def test_up_and_down_offset_the_current_depth_and_hold_heading() -> None:
    helm = AvoidanceHelm(depth_offset_m=2.0)
    up = helm.setpoints(MISSION, _state(heading=1.0, depth=10.0), "up", True)
    assert up.depth_m == 8.0
    assert up.heading_rad == pytest.approx(1.0)
    up2 = helm.setpoints(MISSION, _state(heading=1.3, depth=9.0), "up", True)
    assert up2.depth_m == 7.0
    assert up2.heading_rad == pytest.approx(1.0)  # heading at the start of the action
    down = helm.setpoints(MISSION, _state(heading=1.3, depth=9.0), "down", True)
    assert down.depth_m == 11.0
    assert down.heading_rad == pytest.approx(1.3)  # a new action: new hold


def test_straight_holds_heading_and_depth_at_its_start() -> None:
    helm = AvoidanceHelm()
    helm.setpoints(MISSION, _state(heading=0.7, depth=10.0), "straight", True)
    sp = helm.setpoints(MISSION, _state(heading=0.9, depth=10.5), "straight", True)
    assert sp.heading_rad == pytest.approx(0.7)
    assert sp.depth_m == 10.0


def test_depth_bounds() -> None:
    helm = AvoidanceHelm(depth_offset_m=3.0, min_depth_m=2.0, min_altitude_m=4.0, max_depth_m=30.0)
    assert helm.setpoints(MISSION, _state(depth=3.0), "up", True).depth_m == 2.0
    assert helm.setpoints(MISSION, _state(depth=10.0), "down", True, altitude_m=5.0).depth_m == 11.0
    assert helm.setpoints(MISSION, _state(depth=29.0), "down", True).depth_m == 30.0
    assert (
        helm.setpoints(MISSION, _state(depth=10.0), "down", True, altitude_m=50.0).depth_m == 13.0
    )


def test_takeover_then_release_returns_to_the_mission_line() -> None:
    # a held "left" for 15 s pulls the vehicle off an east-going line; after release the
    # LOS guidance brings it back to within 1 m of the line
    guidance = LOSGuidance([[0, 0, 10], [0, 600, 10]], speed_mps=1.5, lookahead_m=10.0)
    helm = AvoidanceHelm()
    veh = KinematicVehicle()
    s = VehicleState.initial([0, 0, 10], math.pi / 2, 1.5)
    cross = []
    for k in range(1200):
        takeover = 100 <= k < 250
        sp = helm.setpoints(guidance.setpoints(s), s, "left", takeover)
        s = veh.step(s, sp, 0.1)
        cross.append(-float(s.position_ned_m[0]))  # starboard of an east-going path is south
    cross_a = np.array(cross)
    assert cross_a[:250].min() < -10.0  # went well to port
    assert np.abs(cross_a[-100:]).max() < 1.0  # back on the line
    assert helm.active_action is None


def test_unknown_action() -> None:
    with pytest.raises(InputError, match="action must be one of"):
        AvoidanceHelm().setpoints(MISSION, _state(), "backwards", True)


def test_bad_arguments() -> None:
    with pytest.raises(InputError, match="expected Setpoints and VehicleState"):
        AvoidanceHelm().setpoints(None, _state(), "left", True)  # type: ignore[arg-type]


def test_bad_offsets() -> None:
    with pytest.raises(ConfigError, match="heading_offset_rad must be < pi"):
        AvoidanceHelm(heading_offset_rad=4.0)
    with pytest.raises(ConfigError, match="depth_offset_m must be finite and > 0"):
        AvoidanceHelm(depth_offset_m=0.0)
    with pytest.raises(ConfigError, match="max_depth_m must be > min_depth_m"):
        AvoidanceHelm(min_depth_m=5.0, max_depth_m=4.0)
