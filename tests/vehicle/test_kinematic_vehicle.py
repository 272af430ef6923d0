"""KinematicVehicle: exact straight lines and circles, autopilot responses, noise, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam.errors import ConfigError, InputError
from fewbeam.vehicle import KinematicParams, KinematicVehicle, Setpoints, VehicleState


def _run(
    veh: KinematicVehicle,
    state: VehicleState,
    sp: Setpoints,
    duration_s: float,
    dt_s: float = 0.1,
    rng: np.random.Generator | None = None,
) -> list[VehicleState]:
    out = [state]
    for _ in range(round(duration_s / dt_s)):
        out.append(veh.step(out[-1], sp, dt_s, rng))
    return out


@given(
    heading=st.floats(-math.pi, math.pi),
    speed=st.floats(0.5, 2.5),
    dt=st.floats(0.01, 1.0),
)
@settings(max_examples=40, deadline=None)
def test_straight_line_is_exact(heading: float, speed: float, dt: float) -> None:
    veh = KinematicVehicle()
    s0 = VehicleState.initial([5.0, -3.0, 12.0], heading, speed)
    sp = Setpoints(heading_rad=heading, depth_m=12.0, speed_mps=speed)
    s = s0
    for _ in range(10):
        s = veh.step(s, sp, dt)
    travelled = 10 * dt * speed
    expected = [5.0 + travelled * math.cos(heading), -3.0 + travelled * math.sin(heading), 12.0]
    np.testing.assert_allclose(s.position_ned_m, expected, rtol=0, atol=1e-9)
    assert s.t_s == pytest.approx(10 * dt)
    assert s.speed_mps == pytest.approx(speed)


def test_turning_radius_is_speed_over_yaw_rate() -> None:
    params = KinematicParams(max_yaw_rate_rps=0.1)
    veh = KinematicVehicle(params)
    s0 = VehicleState(0.0, [0, 0, 10], [0, 0, 0], [1.5, 0, 0], [0, 0, 0.1])
    # a heading set-point always far to starboard keeps the yaw rate at its limit
    states = [s0]
    for _ in range(400):
        s = states[-1]
        sp = Setpoints(heading_rad=s.heading_rad + 2.0, depth_m=10.0, speed_mps=1.5)
        states.append(veh.step(s, sp, 0.1))
    xy = np.array([s.position_ned_m[:2] for s in states])
    radius = 1.5 / 0.1
    centre = np.array([0.0, radius])  # turning to starboard from heading north
    np.testing.assert_allclose(np.hypot(*(xy - centre).T), radius, rtol=1e-9)
    assert states[10].position_ned_m[1] > 0.0  # to starboard (east)


def test_heading_step_converges_without_overshoot() -> None:
    veh = KinematicVehicle()
    s0 = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    target = math.radians(60.0)
    states = _run(veh, s0, Setpoints(heading_rad=target, depth_m=10.0, speed_mps=1.5), 60.0)
    headings = np.array([s.heading_rad for s in states])
    assert headings.max() <= target + math.radians(0.5)
    assert abs(headings[-1] - target) < math.radians(0.5)
    assert np.all(np.diff(headings) >= -1e-12)  # monotone approach


def test_heading_error_takes_the_short_way_round() -> None:
    veh = KinematicVehicle()
    s0 = VehicleState.initial([0, 0, 10], math.radians(170.0), 1.5)
    sp = Setpoints(heading_rad=math.radians(-170.0), depth_m=10.0, speed_mps=1.5)
    s = veh.step(s0, sp, 1.0)
    assert s.yaw_rate_rps > 0.0  # +20 deg through south, not -340 deg


def test_depth_step_converges_and_respects_pitch_limit() -> None:
    params = KinematicParams()
    veh = KinematicVehicle(params)
    s0 = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    states = _run(veh, s0, Setpoints(heading_rad=0.0, depth_m=20.0, speed_mps=1.5), 90.0)
    pitches = np.array([s.pitch_rad for s in states])
    depths = np.array([s.depth_m for s in states])
    assert pitches.min() >= -params.max_pitch_rad - 1e-12
    assert pitches.min() < -0.5 * params.max_pitch_rad  # dives nose down
    assert abs(depths[-1] - 20.0) < 0.1
    assert depths.max() < 20.0 + 0.5


def test_pitch_override_bypasses_depth_loop() -> None:
    veh = KinematicVehicle()
    s0 = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    sp = Setpoints(heading_rad=0.0, depth_m=10.0, speed_mps=1.5, pitch_rad=math.radians(10))
    states = _run(veh, s0, sp, 20.0)
    assert states[-1].pitch_rad == pytest.approx(math.radians(10), abs=1e-6)
    assert states[-1].depth_m < 10.0 - 2.0  # nose up climbs


def test_speed_first_order_response() -> None:
    params = KinematicParams(tau_speed_s=4.0)
    veh = KinematicVehicle(params)
    s0 = VehicleState.initial([0, 0, 10], 0.0, 1.0)
    s = veh.step(s0, Setpoints(heading_rad=0.0, depth_m=10.0, speed_mps=2.0), 4.0)
    assert s.speed_mps == pytest.approx(2.0 - math.exp(-1.0), rel=1e-12)


def test_speed_is_clipped_to_maximum() -> None:
    veh = KinematicVehicle(KinematicParams(max_speed_mps=2.0))
    s0 = VehicleState.initial([0, 0, 10], 0.0, 2.0)
    s = veh.step(s0, Setpoints(heading_rad=0.0, depth_m=10.0, speed_mps=5.0), 10.0)
    assert s.speed_mps == pytest.approx(2.0)


def test_no_control_authority_at_rest() -> None:
    veh = KinematicVehicle()
    s0 = VehicleState.initial([0, 0, 10], 0.0, 0.0)
    s = veh.step(s0, Setpoints(heading_rad=1.0, depth_m=20.0, speed_mps=0.0), 5.0)
    assert s.heading_rad == 0.0
    assert s.pitch_rad == 0.0


def test_low_speed_reduces_turn_rate() -> None:
    params = KinematicParams(min_control_speed_mps=1.0)
    veh = KinematicVehicle(params)
    sp_fast = Setpoints(heading_rad=2.0, depth_m=10.0, speed_mps=1.5)
    sp_slow = Setpoints(heading_rad=2.0, depth_m=10.0, speed_mps=0.5)
    fast = _run(veh, VehicleState.initial([0, 0, 10], 0.0, 1.5), sp_fast, 3.0)[-1]
    slow = _run(veh, VehicleState.initial([0, 0, 10], 0.0, 0.5), sp_slow, 3.0)[-1]
    assert slow.yaw_rate_rps == pytest.approx(0.5 * fast.yaw_rate_rps, rel=1e-6)


def test_noise_same_seed_same_path_and_different_seed_differs() -> None:
    params = KinematicParams(yaw_rate_noise_rps=0.01, pitch_noise_rad=0.01, speed_noise_mps=0.05)
    veh = KinematicVehicle(params)
    s0 = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    sp = Setpoints(heading_rad=0.0, depth_m=10.0, speed_mps=1.5)
    a = _run(veh, s0, sp, 20.0, rng=np.random.default_rng(7))[-1]
    b = _run(veh, s0, sp, 20.0, rng=np.random.default_rng(7))[-1]
    c = _run(veh, s0, sp, 20.0, rng=np.random.default_rng(8))[-1]
    np.testing.assert_array_equal(a.position_ned_m, b.position_ned_m)
    assert not np.array_equal(a.position_ned_m, c.position_ned_m)


def test_noise_stationary_spread_matches_parameter() -> None:
    sigma = 0.02
    params = KinematicParams(yaw_rate_noise_rps=sigma, max_yaw_rate_rps=1.0)
    veh = KinematicVehicle(params)
    rng = np.random.default_rng(1)
    s = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    rates = []
    for _ in range(3000):
        # commanded heading = current heading: the commanded yaw rate is zero
        s = veh.step(s, Setpoints(heading_rad=s.heading_rad, depth_m=10.0, speed_mps=1.5), 0.1, rng)
        rates.append(s.yaw_rate_rps)
    # OU with tau = 1 s sampled every 0.1 s: ~150 independent samples; 4-sigma bounds on the std
    assert np.std(rates) == pytest.approx(sigma, rel=0.35)


def test_noise_needs_rng() -> None:
    veh = KinematicVehicle(KinematicParams(speed_noise_mps=0.1))
    s0 = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    with pytest.raises(InputError, match="rng must be a Generator"):
        veh.step(s0, Setpoints(heading_rad=0.0, depth_m=10.0, speed_mps=1.5), 0.1)


@pytest.mark.parametrize("dt", [-0.1, 0.0, math.nan, math.inf])
def test_bad_dt(dt: float) -> None:
    veh = KinematicVehicle()
    s0 = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    with pytest.raises(InputError, match="dt_s must be finite and > 0"):
        veh.step(s0, Setpoints(heading_rad=0.0, depth_m=10.0, speed_mps=1.5), dt)


def test_bad_state_type() -> None:
    with pytest.raises(InputError, match="state must be VehicleState"):
        KinematicVehicle().step(
            "x",  # type: ignore[arg-type]
            Setpoints(heading_rad=0.0, depth_m=10.0, speed_mps=1.5),
            0.1,
        )


def test_bad_params() -> None:
    with pytest.raises(ConfigError, match="tau_yaw_s must be finite and > 0"):
        KinematicParams(tau_yaw_s=-1.0)


def test_bad_noise_params() -> None:
    with pytest.raises(ConfigError, match="speed_noise_mps must be finite and >= 0"):
        KinematicParams(speed_noise_mps=-0.1)


def test_pitch_limit_must_be_below_90_degrees() -> None:
    with pytest.raises(ConfigError, match="max_pitch_rad must be < pi/2"):
        KinematicParams(max_pitch_rad=2.0)


def test_params_type_checked() -> None:
    with pytest.raises(ConfigError, match="params must be KinematicParams"):
        KinematicVehicle(object())  # type: ignore[arg-type]


def test_min_turning_radius_matches_simulated_circle_and_low_speed() -> None:
    p = KinematicParams(min_control_speed_mps=1.0)
    assert p.min_turning_radius_m(2.0) == pytest.approx(2.0 / p.max_yaw_rate_rps)
    # below the control speed the authority falls with U: the radius stays U_min / r_max
    assert p.min_turning_radius_m(0.5) == pytest.approx(1.0 / p.max_yaw_rate_rps)
    assert p.min_turning_radius_m(0.0) == math.inf
