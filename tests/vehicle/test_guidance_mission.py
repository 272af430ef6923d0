"""LOS guidance, waypoint helpers and the lawnmower pattern."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam.errors import ConfigError, InputError
from fewbeam.vehicle import (
    KinematicVehicle,
    LOSGuidance,
    Mission,
    Remus100Vehicle,
    VehicleState,
    desired_pitch_to,
    heading_to,
    lawnmower,
)


def test_heading_to_cardinal_directions() -> None:
    assert heading_to([0, 0, 0], [10, 0, 0]) == pytest.approx(0.0)
    assert heading_to([0, 0, 0], [0, 10, 0]) == pytest.approx(math.pi / 2)
    assert heading_to([0, 0, 0], [0, -10, 5]) == pytest.approx(-math.pi / 2)
    assert abs(heading_to([0, 0, 0], [-10, 0, 0])) == pytest.approx(math.pi)


def test_desired_pitch_sign() -> None:
    assert desired_pitch_to([0, 0, 10], [10, 0, 5]) > 0.0  # shallower: nose up
    assert desired_pitch_to([0, 0, 10], [10, 0, 15]) < 0.0
    assert desired_pitch_to([0, 0, 10], [10, 0, 10]) == 0.0


def test_helpers_reject_bad_points() -> None:
    with pytest.raises(InputError, match="waypoint_ned_m must be a finite NED position"):
        heading_to([0, 0, 0], [1, 2])


def test_lawnmower_geometry_starboard() -> None:
    wps = lawnmower([10.0, 20.0, 0.0], math.radians(30.0), 80.0, 15.0, 4, 10.0)
    assert wps.shape == (8, 3)
    np.testing.assert_allclose(wps[:, 2], 10.0)
    np.testing.assert_allclose(wps[0, :2], [10.0, 20.0])
    fwd = np.array([math.cos(math.radians(30)), math.sin(math.radians(30))])
    right = np.array([-fwd[1], fwd[0]])
    for leg in range(4):
        a, b = wps[2 * leg, :2], wps[2 * leg + 1, :2]
        assert np.linalg.norm(b - a) == pytest.approx(80.0)
        direction = (b - a) / 80.0
        np.testing.assert_allclose(direction, fwd if leg % 2 == 0 else -fwd, atol=1e-12)
        # legs are stacked to starboard of the first one, 15 m apart
        assert float((a - wps[0, :2]) @ right) == pytest.approx(15.0 * leg)
    for leg in range(3):  # turn segments are perpendicular and leg_spacing long
        assert np.linalg.norm(wps[2 * leg + 2, :2] - wps[2 * leg + 1, :2]) == pytest.approx(15.0)


def test_lawnmower_port_mirrors_starboard() -> None:
    stbd = lawnmower([0, 0, 0], 0.0, 50.0, 10.0, 3, 5.0)
    port = lawnmower([0, 0, 0], 0.0, 50.0, 10.0, 3, 5.0, first_turn="port")
    np.testing.assert_allclose(port[:, 0], stbd[:, 0])
    np.testing.assert_allclose(port[:, 1], -stbd[:, 1])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"leg_length_m": 0.0}, "leg_length_m must be finite and > 0"),
        ({"leg_spacing_m": -1.0}, "leg_spacing_m must be finite and > 0"),
        ({"n_legs": 0}, "n_legs must be an integer >= 1"),
        ({"first_turn": "left"}, "first_turn must be 'starboard' or 'port'"),
    ],
)
def test_lawnmower_errors(kwargs: dict[str, object], match: str) -> None:
    args: dict[str, object] = {
        "origin_ned_m": [0, 0, 0],
        "heading_rad": 0.0,
        "leg_length_m": 50.0,
        "leg_spacing_m": 10.0,
        "n_legs": 2,
        "depth_m": 10.0,
    }
    args.update(kwargs)
    with pytest.raises(ConfigError, match=match):
        lawnmower(**args)  # type: ignore[arg-type]


def test_mission_errors() -> None:
    with pytest.raises(ConfigError, match=r"waypoints must have shape \(n, 3\)"):
        Mission(np.zeros((3, 2)), 1.5)
    with pytest.raises(ConfigError, match="waypoint 1 is not finite"):
        Mission([[0, 0, 0], [np.nan, 0, 0]], 1.5)
    with pytest.raises(ConfigError, match="speed_mps must be finite and > 0"):
        Mission([[0, 0, 0]], 0.0)


def test_los_errors() -> None:
    with pytest.raises(ConfigError, match="lookahead_m must be finite and > 0"):
        LOSGuidance([[10, 0, 0]], speed_mps=1.5, lookahead_m=0.0)
    g = LOSGuidance([[10, 0, 0]], speed_mps=1.5)
    with pytest.raises(InputError, match="position_ned_m must be a finite NED position"):
        g.update([0, math.nan, 0])


@given(e=st.floats(-50.0, 50.0), delta=st.floats(1.0, 40.0))
@settings(max_examples=40, deadline=None)
def test_los_heading_law(e: float, delta: float) -> None:
    # path due east from the origin: psi_d = pi/2 - atan(e / delta), e positive to starboard
    g = LOSGuidance([[0, 0, 0], [0, 1000, 0]], speed_mps=1.0, lookahead_m=delta)
    g.update([0, 0, 0])  # reach the first waypoint: the active segment is the east-going one
    out = g.update([-e, 100.0, 0.0])  # starboard of an east-going path is south (-north)
    assert out.cross_track_m == pytest.approx(e, abs=1e-9)
    assert out.heading_rad == pytest.approx(math.pi / 2 - math.atan(e / delta), abs=1e-9)


def test_los_switches_on_passing_the_perpendicular() -> None:
    g = LOSGuidance([[100, 0, 10], [100, 100, 10]], speed_mps=1.0, acceptance_radius_m=1.0)
    g.update([0, 0, 10])  # the first segment starts here and runs north
    assert g.active_index == 0
    g.update([100.5, 30, 10])  # 30 m from the waypoint but past its normal
    assert g.active_index == 1


def test_los_depth_ramps_along_the_segment() -> None:
    g = LOSGuidance([[0, 0, 10], [100, 0, 20]], speed_mps=1.0, lookahead_m=10.0)
    g.update([0, 0, 10])
    assert g.update([40, 0, 10]).depth_m == pytest.approx(15.0)
    assert g.update([95, 0, 10]).depth_m == pytest.approx(20.0)


def _fly(mission: Mission, vehicle: KinematicVehicle | Remus100Vehicle, t_max_s: float) -> tuple:
    g = LOSGuidance.from_mission(mission, lookahead_m=8.0)
    s = VehicleState.initial([-5.0, 0.0, 10.0], 0.0, mission.speed_mps)
    reached: list[int] = []
    path = [s.position_ned_m]
    while s.t_s < t_max_s and not g.finished:
        before = g.active_index
        sp = g.setpoints(s)
        if g.active_index != before or g.finished:
            reached.extend(range(before, g.active_index + (1 if g.finished else 0)))
        s = vehicle.step(s, sp, 0.1)
        path.append(s.position_ned_m)
    return g, reached, np.array(path), s


def test_los_flies_a_lawnmower_with_the_kinematic_vehicle() -> None:
    wps = lawnmower([0, 0, 0], 0.0, 60.0, 20.0, 4, 10.0)
    mission = Mission(wps, speed_mps=1.5, acceptance_radius_m=4.0)
    g, reached, path, _ = _fly(mission, KinematicVehicle(), 600.0)
    assert g.finished
    assert reached == list(range(len(wps)))
    for wp in wps:  # every waypoint is passed close by
        assert np.min(np.hypot(*(path[:, :2] - wp[:2]).T)) < 6.0
    assert np.abs(path[:, 2] - 10.0).max() < 0.5


def test_los_flies_a_short_mission_with_the_remus() -> None:
    wps = np.array([[40.0, 0.0, 10.0], [40.0, 30.0, 12.0]])
    mission = Mission(wps, speed_mps=1.5, acceptance_radius_m=4.0)
    g, reached, _, _ = _fly(mission, Remus100Vehicle(), 120.0)
    assert g.finished
    assert reached == [0, 1]
