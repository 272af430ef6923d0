"""Remus100Autopilot / Remus100Vehicle: step responses of the heading, depth and speed loops."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fewbeam.errors import ConfigError, InputError
from fewbeam.vehicle import (
    Remus100,
    Remus100Autopilot,
    Remus100AutopilotGains,
    Remus100Params,
    Remus100Vehicle,
    Setpoints,
    VehicleState,
)


def _run(sp: Setpoints, duration_s: float, start: VehicleState | None = None) -> np.ndarray:
    veh = Remus100Vehicle()
    s = start if start is not None else VehicleState.initial([0, 0, 10], 0.0, 1.5)
    rows = []
    for _ in range(round(duration_s / 0.1)):
        s = veh.step(s, sp, 0.1)
        rows.append([s.t_s, s.heading_rad, s.depth_m, s.speed_mps, s.pitch_rad])
    return np.array(rows)


def _settling_time(t: np.ndarray, x: np.ndarray, target: float, tol: float) -> float:
    outside = np.nonzero(np.abs(x - target) > tol)[0]
    return 0.0 if outside.size == 0 else float(t[outside[-1]])


def test_heading_step_settles_within_25_s() -> None:
    # 45 deg step at 1.5 m/s: within 2 deg after 25 s, overshoot below 3 deg
    target = math.radians(45.0)
    out = _run(Setpoints(heading_rad=target, depth_m=10.0, speed_mps=1.5), 40.0)
    assert _settling_time(out[:, 0], out[:, 1], target, math.radians(2.0)) < 25.0
    assert out[:, 1].max() < target + math.radians(3.0)
    assert np.abs(out[:, 2] - 10.0).max() < 0.3  # depth held while turning


def test_heading_step_to_port() -> None:
    target = math.radians(-45.0)
    out = _run(Setpoints(heading_rad=target, depth_m=10.0, speed_mps=1.5), 40.0)
    assert _settling_time(out[:, 0], out[:, 1], target, math.radians(2.0)) < 25.0


def test_depth_step_settles_within_25_s() -> None:
    # 5 m step down at 1.5 m/s: within 0.5 m after 25 s, overshoot below 0.6 m
    out = _run(Setpoints(heading_rad=0.0, depth_m=15.0, speed_mps=1.5), 40.0)
    assert _settling_time(out[:, 0], out[:, 2], 15.0, 0.5) < 25.0
    assert out[:, 2].max() < 15.6
    assert out[:, 4].min() < 0.0  # dived nose down
    assert np.abs(out[:, 1]).max() < math.radians(2.0)  # heading held while diving


def test_depth_step_up() -> None:
    out = _run(Setpoints(heading_rad=0.0, depth_m=5.0, speed_mps=1.5), 40.0)
    assert _settling_time(out[:, 0], out[:, 2], 5.0, 0.5) < 25.0
    assert out[:, 4].max() > 0.0


def test_speed_step_settles() -> None:
    out = _run(Setpoints(heading_rad=0.0, depth_m=10.0, speed_mps=2.0), 30.0)
    assert _settling_time(out[:, 0], out[:, 3], 2.0, 0.05) < 20.0


def test_pitch_override() -> None:
    sp = Setpoints(heading_rad=0.0, depth_m=10.0, speed_mps=1.5, pitch_rad=math.radians(8.0))
    out = _run(sp, 20.0)
    assert out[-1, 4] == pytest.approx(math.radians(8.0), abs=math.radians(1.5))
    assert out[-1, 2] < 10.0 - 1.0


def test_reset_makes_runs_repeatable() -> None:
    veh = Remus100Vehicle()
    sp = Setpoints(heading_rad=0.5, depth_m=12.0, speed_mps=1.5)
    s0 = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    first = s0
    for _ in range(30):
        first = veh.step(first, sp, 0.1)
    veh.reset()
    second = s0
    for _ in range(30):
        second = veh.step(second, sp, 0.1)
    np.testing.assert_array_equal(first.position_ned_m, second.position_ned_m)


def test_autopilot_signs() -> None:
    ap = Remus100Autopilot(Remus100())
    s = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    c = ap.controls(s, Setpoints(heading_rad=0.2, depth_m=5.0, speed_mps=2.0), 0.02)
    assert c.rudder_rad > 0.0  # turn to starboard
    assert c.stern_plane_rad > 0.0  # nose up to rise
    assert c.propeller_rpm > Remus100().trim_rpm(1.5)


def test_bad_gain() -> None:
    with pytest.raises(ConfigError, match="heading_kp must be finite and >= 0"):
        Remus100AutopilotGains(heading_kp=-1.0)


def test_bad_pitch_limit() -> None:
    with pytest.raises(ConfigError, match=r"max_pitch_rad must lie in \(0, pi/2\)"):
        Remus100AutopilotGains(max_pitch_rad=0.0)


def test_autopilot_model_type() -> None:
    with pytest.raises(ConfigError, match="model must be Remus100"):
        Remus100Autopilot(object())  # type: ignore[arg-type]


def test_vehicle_bad_dt() -> None:
    s = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    with pytest.raises(InputError, match="dt_s must be finite and > 0"):
        Remus100Vehicle().step(s, Setpoints(heading_rad=0.0, depth_m=10.0, speed_mps=1.5), -1.0)


def test_vehicle_bad_setpoints() -> None:
    s = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    with pytest.raises(InputError, match="setpoints must be Setpoints"):
        Remus100Vehicle().step(s, None, 0.1)  # type: ignore[arg-type]


def test_default_internal_step_converges_to_a_fine_step() -> None:
    # the default RK4 step (0.05 s) against a 0.005 s reference on a turning dive
    sp = Setpoints(heading_rad=1.0, depth_m=15.0, speed_mps=1.8)
    finals = []
    for h in (None, 0.005):
        params = Remus100Params() if h is None else Remus100Params(internal_step_s=h)
        veh = Remus100Vehicle(params)
        s = VehicleState.initial([0, 0, 10], 0.0, 1.5)
        for _ in range(300):
            s = veh.step(s, sp, 0.1)
        finals.append(s)
    assert np.linalg.norm(finals[0].position_ned_m - finals[1].position_ned_m) < 0.05
    assert abs(finals[0].heading_rad - finals[1].heading_rad) < math.radians(0.2)
