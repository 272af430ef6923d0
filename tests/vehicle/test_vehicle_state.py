"""VehicleState and Setpoints validate at construction; conventions of the accessors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fewbeam.errors import InputError
from fewbeam.vehicle import Setpoints, VehicleState, wrap_angle_rad


def test_accessors_follow_conventions() -> None:
    s = VehicleState(2.0, [1, 2, 7.5], [0.1, -0.2, 1.0], [3.0, 4.0, 0.0], [0.0, 0.05, -0.1])
    assert s.depth_m == 7.5
    assert s.heading_rad == 1.0
    assert s.pitch_rad == -0.2
    assert s.roll_rad == 0.1
    assert s.speed_mps == pytest.approx(5.0)
    assert s.yaw_rate_rps == -0.1
    assert not s.position_ned_m.flags.writeable


def test_velocity_ned_heading_east_and_nose_up() -> None:
    east = VehicleState.initial([0, 0, 0], math.pi / 2, 2.0)
    np.testing.assert_allclose(east.velocity_ned_mps(), [0.0, 2.0, 0.0], atol=1e-12)
    climb = VehicleState.initial([0, 0, 0], 0.0, 1.0, pitch_rad=math.radians(30))
    v = climb.velocity_ned_mps()
    assert v[2] == pytest.approx(-0.5)  # nose up: moving up, i.e. towards -z


def test_to_nav_state_copies_fields() -> None:
    s = VehicleState(1.0, [0, 0, 10], [0, 0.1, 7.0], [1.5, 0.1, 0.0], [0, 0.02, 0.03])
    nav = s.to_nav_state(altitude_m=12.0)
    assert nav.speed_mps == 1.5
    assert nav.sway_mps == 0.1
    assert nav.yaw_rate_rps == 0.03
    assert nav.pitch_rate_rps == 0.02
    assert nav.heading_rad == pytest.approx(wrap_angle_rad(7.0))
    assert nav.altitude_m == 12.0


@pytest.mark.parametrize("angle", [-7.0, -math.pi, 0.0, 3.0, math.pi, 10.0])
def test_wrap_angle_range_and_equivalence(angle: float) -> None:
    w = wrap_angle_rad(angle)
    assert -math.pi <= w < math.pi
    assert math.cos(w) == pytest.approx(math.cos(angle))
    assert math.sin(w) == pytest.approx(math.sin(angle), abs=1e-12)


def test_nan_state_is_rejected() -> None:
    with pytest.raises(InputError, match="position_ned_m must be finite"):
        VehicleState(0.0, [0, np.nan, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0])


def test_nan_time_is_rejected() -> None:
    with pytest.raises(InputError, match="t_s must be finite"):
        VehicleState(math.nan, [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0])


def test_wrong_shape_is_rejected() -> None:
    with pytest.raises(InputError, match=r"euler_rad must have shape \(3,\)"):
        VehicleState(0.0, [0, 0, 0], [0, 0], [0, 0, 0], [0, 0, 0])


def test_non_numeric_is_rejected() -> None:
    with pytest.raises(InputError, match="rates_body_rps must be a numeric array"):
        VehicleState(0.0, [0, 0, 0], [0, 0, 0], [0, 0, 0], ["a", "b", None])


def test_setpoints_negative_speed() -> None:
    with pytest.raises(InputError, match="speed_mps must be >= 0"):
        Setpoints(heading_rad=0.0, depth_m=1.0, speed_mps=-1.0)


def test_setpoints_nan_heading() -> None:
    with pytest.raises(InputError, match="heading_rad must be finite"):
        Setpoints(heading_rad=math.nan, depth_m=1.0, speed_mps=1.0)


def test_setpoints_pitch_out_of_range() -> None:
    with pytest.raises(InputError, match=r"pitch_rad must lie in \(-pi/2, pi/2\)"):
        Setpoints(heading_rad=0.0, depth_m=1.0, speed_mps=1.0, pitch_rad=2.0)


def test_setpoints_bool_is_not_a_number() -> None:
    with pytest.raises(InputError, match="depth_m must be a real number"):
        Setpoints(heading_rad=0.0, depth_m=True, speed_mps=1.0)
