"""The decision's trajectory model derived from the vehicle models, and fitted to run logs.

The derived model must fly like the vehicle: its nominal trajectories are integrated by the
decision's own code (``TrajectoryEnsemble.sample(...).at_speed(...)``) and compared with
the vehicle's step response under the helm.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from fewbeam.decision import TrajectoryEnsemble, TrajectoryModel
from fewbeam.errors import InputError
from fewbeam.vehicle import (
    AvoidanceHelm,
    KinematicParams,
    KinematicVehicle,
    Remus100,
    Remus100Controls,
    Remus100Vehicle,
    Setpoints,
    StepResponse,
    VehicleState,
    fit_held_manoeuvres,
    trajectory_model_from_vehicle,
    vehicle_step_response,
)

HORIZON_S = 12.0

#: Largest position error (m) and course / flight-path angle error (deg) of the derived
#: model against the vehicle over the 12 s horizon, per vehicle model. The kinematic
#: model has the derived model's own form, so only the helm's 0.1 s update shows; the
#: REMUS-100's responses are of higher order (fin servos, sideslip, autopilot
#: integrators), measured at 0.23 m (turn) / 0.13 m (climb), 0.65 deg course and 3.6 deg
#: flight path (its climb starts with a delay a first-order lag cannot have).
TOLERANCE = {
    "kinematic": {"position_m": 0.05, "course_deg": 0.3, "flight_path_deg": 0.3},
    "remus100": {"position_m": 0.5, "course_deg": 1.5, "flight_path_deg": 4.5},
}
VEHICLES = {"kinematic": KinematicVehicle, "remus100": Remus100Vehicle}


def _model_path(model: TrajectoryModel, action: str, speed_mps: float) -> Any:
    ens = TrajectoryEnsemble.sample(model, ("straight", action), 1, np.random.default_rng(0))
    ts = ens.at_speed(speed_mps, horizon_s=HORIZON_S, step_m=0.05)
    return ts.t_s, ts.points(action)[0]


def _angles(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d = np.diff(points, axis=0)
    course = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    gamma = np.arctan2(-d[:, 2], np.hypot(d[:, 0], d[:, 1]))
    return course, gamma


@pytest.mark.parametrize("speed_mps", [1.0, 1.5, 2.0])
@pytest.mark.parametrize("name", ["kinematic", "remus100"])
@pytest.mark.parametrize("action", ["right", "up"])
def test_derived_model_flies_like_the_vehicle(name: str, speed_mps: float, action: str) -> None:
    vehicle = VEHICLES[name]()
    model = trajectory_model_from_vehicle(vehicle, speed_mps, horizon_s=HORIZON_S)
    response = vehicle_step_response(vehicle, speed_mps, action, horizon_s=HORIZON_S)
    t_model, points = _model_path(model, action, speed_mps)
    tol = TOLERANCE[name]
    # Position against time, in the start's level frame.
    at = np.column_stack([np.interp(response.t_s, t_model, points[:, k]) for k in range(3)])
    error_m = np.linalg.norm(at - response.position_m, axis=1)
    assert error_m.max() < tol["position_m"], error_m.max()
    # Direction of travel against time (the model's heading is its course).
    course, gamma = _angles(points)
    t_mid = 0.5 * (t_model[1:] + t_model[:-1])
    if action == "right":
        got, flown, key = course, response.course_rad, "course_deg"
    else:
        got, flown, key = gamma, response.flight_path_rad, "flight_path_deg"
    err_deg = np.degrees(np.abs(np.interp(response.t_s[1:], t_mid, got) - flown[1:]))
    assert err_deg.max() < tol[key], err_deg.max()
    # The distance flown agrees with the speed (the model runs at nav speed = surge).
    assert np.linalg.norm(points[-1]) == pytest.approx(
        np.linalg.norm(response.position_m[-1]), rel=0.03
    )


def test_remus100_at_2_mps_turns_at_what_it_flies_not_at_10_deg_s() -> None:
    # Measured with this code (docs/vehicle.md): 5.87 deg/s at 2 m/s, 4.12 at 1.5 m/s,
    # 2.47 at 1.0 m/s. The issue expected 3-5 deg/s near 1.5-2 m/s; the model flies that
    # at 1.5 m/s, and at 2 m/s it turns at 5.9 deg/s (a 19.5 m radius; the radius shrinks
    # with speed, from 23 m at 1 m/s, so the rate grows faster than the speed).
    model = trajectory_model_from_vehicle(Remus100Vehicle(), 2.0)
    assert math.degrees(model.turn_rate_rps) == pytest.approx(5.87, abs=0.1)
    assert 0.6 < model.yaw_tau_s < 1.1
    # An independent check: with the helm's 30 deg heading offset the heading PID reaches
    # full rudder (15 deg), so the derived rate is the open-loop rate at full rudder and
    # trim rpm (measured 1.6 % above it: the fit over 12 s sees the start of the turn).
    auv = Remus100()
    state = VehicleState.initial([0.0, 0.0, 50.0], 0.0, 2.0)
    full = Remus100Controls(auv.params.max_fin_rad, 0.0, auv.trim_rpm(2.0))
    state = auv.step(state, full, 30.0)
    assert model.turn_rate_rps == pytest.approx(state.yaw_rate_rps, rel=0.03)
    # The old hand-set default turned 1.5 times faster than the vehicle can.
    assert model.turn_rate_rps < 0.7 * TrajectoryModel().turn_rate_rps


@pytest.mark.parametrize("name", ["kinematic", "remus100"])
def test_left_and_down_are_mirror_images_of_right_and_up(name: str) -> None:
    vehicle = VEHICLES[name]()

    def fly(action: str) -> StepResponse:
        return vehicle_step_response(vehicle, 1.5, action, horizon_s=HORIZON_S)

    right, left, up, down = fly("right"), fly("left"), fly("up"), fly("down")
    # The REMUS-100's propeller torque rolls it a little: measured 0.03 deg and 4 mm.
    np.testing.assert_allclose(left.course_rad, -right.course_rad, atol=math.radians(0.1))
    np.testing.assert_allclose(left.position_m[:, 1], -right.position_m[:, 1], atol=0.02)
    np.testing.assert_allclose(left.position_m[:, 0], right.position_m[:, 0], atol=0.02)
    np.testing.assert_allclose(down.flight_path_rad, -up.flight_path_rad, atol=math.radians(0.1))
    np.testing.assert_allclose(down.position_m[:, 2], -up.position_m[:, 2], atol=0.02)


def test_derived_kinematic_model_reads_the_helm_and_autopilot_gains() -> None:
    # Under the helm the heading error stays near 30 deg, so the kinematic autopilot asks
    # K_psi * 30 deg = 6.0 deg/s (below its 8.6 deg/s limit), lagged by tau_yaw = 1 s; the
    # depth loop asks K_z * 3 m = 17.2 deg of pitch, lagged by tau_pitch = 1 s.
    p = KinematicParams()
    model = trajectory_model_from_vehicle(KinematicVehicle(p), 1.5)
    assert model.turn_rate_rps == pytest.approx(p.heading_gain_per_s * math.radians(30), rel=0.01)
    assert model.yaw_tau_s == pytest.approx(p.tau_yaw_s, rel=0.02)
    assert model.pitch_rad == pytest.approx(p.depth_gain_rad_per_m * 3.0, rel=0.01)
    assert model.pitch_tau_s == pytest.approx(p.tau_pitch_s, rel=0.02)
    assert model.full_control_speed_mps == p.min_control_speed_mps
    # A bigger heading offset turns at the autopilot's limit.
    fast = trajectory_model_from_vehicle(
        KinematicVehicle(p), 1.5, AvoidanceHelm(heading_offset_rad=math.radians(60))
    )
    assert fast.turn_rate_rps == pytest.approx(p.max_yaw_rate_rps, rel=0.01)


def test_derivation_is_cached_on_the_vehicle_parameters() -> None:
    a = trajectory_model_from_vehicle(Remus100Vehicle(), 1.7)
    b = trajectory_model_from_vehicle(Remus100Vehicle(), 1.7)  # another instance, same model
    assert a is b
    assert trajectory_model_from_vehicle(Remus100Vehicle(), 1.8) is not a
    assert trajectory_model_from_vehicle(Remus100Vehicle(), 1.7, horizon_s=10.0) is not a


def test_derivation_does_not_step_the_callers_vehicle() -> None:
    vehicle = Remus100Vehicle()
    state = VehicleState.initial([0.0, 0.0, 10.0], 0.0, 1.5)
    trajectory_model_from_vehicle(vehicle, 1.6)
    assert vehicle.model.actuators is None
    hold = Setpoints(heading_rad=0.0, depth_m=10.0, speed_mps=1.5)
    assert vehicle.step(state, hold, 0.1).t_s == pytest.approx(0.1)


def test_process_noise_gives_seeded_spreads() -> None:
    p = KinematicParams(
        yaw_rate_noise_rps=math.radians(0.5),
        pitch_noise_rad=math.radians(0.5),
        speed_noise_mps=0.05,
    )
    vehicle = KinematicVehicle(p)
    with pytest.raises(InputError, match="process noise, so rng must be a Generator"):
        trajectory_model_from_vehicle(vehicle, 1.5)
    a = trajectory_model_from_vehicle(vehicle, 1.5, rng=np.random.default_rng(3))
    b = trajectory_model_from_vehicle(vehicle, 1.5, rng=np.random.default_rng(3))
    c = trajectory_model_from_vehicle(vehicle, 1.5, rng=np.random.default_rng(4))
    assert a is b  # same seeds drawn: cached
    assert a != c
    quiet = trajectory_model_from_vehicle(KinematicVehicle(), 1.5)
    assert a.turn_rate_std_rps > quiet.turn_rate_std_rps
    assert a.pitch_std_rad > quiet.pitch_std_rad
    assert a.hold_yaw_rate_std_rps > 0.0
    assert a.hold_pitch_std_rad > 0.0
    assert quiet.hold_yaw_rate_std_rps == 0.0
    assert quiet.hold_pitch_std_rad == 0.0
    assert a.speed_rel_std > quiet.speed_rel_std == pytest.approx(0.05)
    # The nominal responses are those of the noise-free model.
    assert a.turn_rate_rps == quiet.turn_rate_rps


def test_speed_perturbation_sets_the_remus_turn_spread() -> None:
    # The REMUS-100's full-rudder turning radius shrinks with speed (the rudder moment grows
    # as U², the linear yaw damping M66/T_yaw does not), so a 5 % speed spread is a larger
    # rate spread: the open-loop rate's elasticity is 1.28 at 1.5 m/s, the derived model's
    # spread 1.47 x 5 % (its rates at 1.5 +- 5 % also differ in the fitted lag).
    model = trajectory_model_from_vehicle(Remus100Vehicle(), 1.5)

    def full_rudder_rate(speed_mps: float) -> float:
        auv = Remus100()
        s = VehicleState.initial([0.0, 0.0, 50.0], 0.0, speed_mps)
        cmd = Remus100Controls(auv.params.max_fin_rad, 0.0, auv.trim_rpm(speed_mps))
        return auv.step(s, cmd, 30.0).yaw_rate_rps

    elasticity = (full_rudder_rate(1.575) - full_rudder_rate(1.425)) / (0.1 * full_rudder_rate(1.5))
    assert elasticity > 1.1
    ratio = model.turn_rate_std_rps / (0.05 * model.turn_rate_rps)
    assert ratio == pytest.approx(elasticity, rel=0.25)
    none = trajectory_model_from_vehicle(Remus100Vehicle(), 1.5, speed_rel_std=0.0)
    assert none.turn_rate_std_rps == 0.0
    assert none.speed_rel_std == 0.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"speed_mps": 0.0}, "speed_mps must be finite and > 0"),
        ({"speed_mps": "1.5"}, "speed_mps must be a real number"),
        ({"helm": "left"}, "helm must be an AvoidanceHelm"),
        ({"n_repeats": 1}, "n_repeats must be an integer >= 2"),
        ({"speed_rel_std": 1.0}, "speed_rel_std must be < 1"),
        ({"horizon_s": 0.1}, "horizon_s = 0.1 s must span at least two control intervals"),
        ({"dynamics_step_s": 0.2}, "must not exceed control_interval_s"),
        ({"rng": 3}, "rng must be a numpy Generator"),
    ],
)
def test_derivation_errors(kwargs: dict[str, Any], match: str) -> None:
    args: dict[str, Any] = {"speed_mps": 1.5, **kwargs}
    with pytest.raises(InputError, match=match):
        trajectory_model_from_vehicle(KinematicVehicle(), **args)


def test_step_response_errors() -> None:
    with pytest.raises(InputError, match="action must be one of"):
        vehicle_step_response(KinematicVehicle(), 1.5, "back")
    with pytest.raises(InputError, match="vehicle must implement Vehicle"):
        vehicle_step_response("remus", 1.5, "right")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="leaves no room for a 12 s dive"):
        vehicle_step_response(KinematicVehicle(), 1.5, "down", AvoidanceHelm(max_depth_m=20.0))


# ----------------------------------------------------------------------- from a record
def _first_order_turn(
    r_c: float, tau: float, rate0: float, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    lag = tau * -np.expm1(-t / tau)
    heading = r_c * (t - lag) + rate0 * lag
    rate = r_c + (rate0 - r_c) * np.exp(-t / tau)
    return heading, rate


def test_fit_recovers_a_first_order_response_from_a_moving_start() -> None:
    t = np.arange(0.0, 20.0, 0.1)
    n = t.size
    # Straight for 2 s turning gently, then 'left' held 8 s from a 1 deg/s turn to port,
    # then released, then 'up' held 8 s.
    psi = np.zeros(n)
    rate = np.full(n, math.radians(-1.0))
    i0, i1 = 20, 100
    seg = t[i0 : i1 + 1] - t[i0]
    h, r = _first_order_turn(math.radians(-5.0), 1.5, math.radians(-1.0), seg)
    psi[:i0] = math.radians(-1.0) * (t[:i0] - t[i0])
    psi[i0 : i1 + 1] = h
    psi[i1 + 1 :] = psi[i1]
    rate[i0 : i1 + 1] = r
    rate[i1 + 1 :] = 0.0
    theta = np.zeros(n)
    j0, j1 = 110, 190
    tc = t[j0 : j1 + 1] - t[j0]
    theta[j0 : j1 + 1] = math.radians(12.0) * -np.expm1(-tc / 2.0)
    theta[j1 + 1 :] = theta[j1]
    action = ["straight"] * n
    takeover = np.zeros(n, dtype=bool)
    action[i0:i1] = ["left"] * (i1 - i0)
    takeover[i0:i1] = True
    action[j0:j1] = ["up"] * (j1 - j0)
    takeover[j0:j1] = True
    fit = fit_held_manoeuvres(
        t, psi, theta, np.full(n, 1.5), action, takeover, yaw_rate_rps=rate, source="synthetic"
    )
    m = fit.model
    assert (fit.n_turns, fit.n_climbs, fit.n_holds) == (1, 1, 0)
    assert math.degrees(m.turn_rate_rps) == pytest.approx(5.0, rel=1e-3)
    assert m.yaw_tau_s == pytest.approx(1.5, rel=1e-3)
    assert math.degrees(m.pitch_rad) == pytest.approx(12.0, rel=1e-3)
    assert m.pitch_tau_s == pytest.approx(2.0, rel=1e-3)
    assert "fitted to 1 turn segment" in fit.notes["turn_rate_rps"]
    assert fit.notes["hold_yaw_rate_std_rps"].startswith("default: no held 'straight'")
    assert m.turn_rate_std_rps == TrajectoryModel().turn_rate_std_rps  # one segment: default


def test_fit_error_names_the_record_and_what_is_missing() -> None:
    t = np.arange(0.0, 10.0, 0.1)
    n = t.size
    with pytest.raises(InputError, match=r"^log\.nc: no held manoeuvre .* found 0 action"):
        fit_held_manoeuvres(
            t, 0 * t, 0 * t, 1.5 + 0 * t, ["straight"] * n, [False] * n, source="log.nc"
        )
    # Held 1.5 s only, shorter than the 2 s asked for.
    tk = t < 1.5
    with pytest.raises(InputError, match="held at least 2 s"):
        fit_held_manoeuvres(t, 0 * t, 0 * t, 1.5 + 0 * t, ["right"] * n, tk, source="log.nc")
    # Held long enough, but too short for the lag it shows.
    slow = np.radians(5.0) * (t - 20.0 * -np.expm1(-t / 20.0))
    with pytest.raises(InputError, match="too short to fit"):
        fit_held_manoeuvres(t, slow, 0 * t, 1.5 + 0 * t, ["right"] * n, [True] * n)


# ---------------------------------------------------------------- closed loop and CLI
@pytest.fixture(scope="module")
def run_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A short head_on_sphere run: the sphere 35 m ahead, 25 s (one held turn)."""
    from fewbeam.io import write_run_log
    from fewbeam.scenario import build_run_setup, load_scenario, run_closed_loop
    from fewbeam.scenario._output import record_to_run_log

    sc = load_scenario(
        "head_on_sphere",
        overrides={"scenario.duration_s": 25.0, "targets[0].centre_ned_m": [35.0, 0.0, 10.0]},
    )
    record = run_closed_loop(build_run_setup(sc))
    path = tmp_path_factory.mktemp("fit") / "run.nc"
    write_run_log(path, record_to_run_log(record, created_utc="2026-01-01T00:00:00+00:00"))
    return path


@pytest.mark.tools
def test_fit_from_a_closed_loop_log_matches_the_derivation(run_log: Path) -> None:
    from fewbeam.io import fit_trajectory_log, fit_trajectory_model, read_run_log

    fit = fit_trajectory_log(run_log)
    assert fit.n_turns >= 1, fit
    derived = trajectory_model_from_vehicle(KinematicVehicle(), 1.5)
    # The kinematic vehicle has the model's form, and the log holds its exact state.
    assert fit.model.turn_rate_rps == pytest.approx(derived.turn_rate_rps, rel=0.01)
    assert fit.model.yaw_tau_s == pytest.approx(derived.yaw_tau_s, rel=0.05)
    assert fit.course_rms_rad < math.radians(0.1)
    assert fit_trajectory_model(read_run_log(run_log)) == fit.model


@pytest.mark.tools
def test_fit_from_a_log_without_a_manoeuvre_says_so(run_log: Path, tmp_path: Path) -> None:
    from fewbeam.io import fit_trajectory_model, read_run_log, write_run_log

    log = read_run_log(run_log)
    assert log.avoidance is not None
    quiet = dataclasses.replace(
        log,
        avoidance=dataclasses.replace(log.avoidance, takeover=np.zeros(log.n_pings, bool)),
    )
    path = tmp_path / "quiet.nc"
    write_run_log(path, quiet)
    with pytest.raises(InputError, match=r"quiet\.nc: no held manoeuvre to fit"):
        fit_trajectory_model(path)
    with pytest.raises(InputError, match="no Avoidance group"):
        fit_trajectory_model(dataclasses.replace(log, avoidance=None))


@pytest.mark.tools
def test_cli_fit_trajectories(run_log: Path, tmp_path: Path) -> None:
    import tomllib

    from typer.testing import CliRunner

    from fewbeam.cli import app
    from fewbeam.scenario import build_avoider_config, load_scenario

    out = tmp_path / "traj.toml"
    result = CliRunner().invoke(app, ["fit-trajectories", str(run_log), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "[avoider.trajectories]" in result.stdout
    assert f"wrote {out}" in result.stderr
    table = tomllib.loads(out.read_text(encoding="utf-8"))
    assert table["avoider"]["trajectories"]["source"] == "manual"
    assert table["avoider"]["trajectories"]["turn_rate_deg_s"] == pytest.approx(5.95, abs=0.01)
    # The snippet is a valid [avoider.trajectories] table of a scenario.
    sc = load_scenario("head_on_sphere", overrides={"avoider": table["avoider"]})
    model = build_avoider_config(sc).decision.trajectory_model
    assert math.degrees(model.turn_rate_rps) == pytest.approx(5.95, abs=0.01)

    missing = CliRunner().invoke(app, ["fit-trajectories", str(tmp_path / "nope.nc")])
    assert missing.exit_code == 2
    assert "error: " in missing.stderr
    assert "nope.nc: no such run log" in missing.stderr
    bad = CliRunner().invoke(app, ["fit-trajectories", str(run_log), "--min-duration", "0"])
    assert bad.exit_code == 2
    assert "--min-duration" in bad.stderr


# -------------------------------------------------------------- scenarios and campaigns
@pytest.mark.tools
def test_remus100_scenario_and_campaign_get_the_derived_model() -> None:
    from fewbeam.campaign import build_setup, load_campaign, run_spec
    from fewbeam.scenario import build_avoider_config, load_scenario

    sc = load_scenario("head_on_sphere", overrides={"vehicle": {"model": "remus100"}})
    model = build_avoider_config(sc).decision.trajectory_model
    expected = trajectory_model_from_vehicle(
        Remus100Vehicle(), 1.5, rng=np.random.default_rng(0), dynamics_step_s=0.02
    )
    assert model == expected
    assert math.degrees(model.turn_rate_rps) == pytest.approx(4.12, abs=0.1)
    campaign = load_campaign("beams", overrides={"base.vehicle": "remus100"})
    setup = build_setup(campaign, run_spec(campaign, 0))
    assert isinstance(setup.vehicle, Remus100Vehicle)
    got = setup.avoider.decision.trajectory_model
    speed = setup.mission.speed_mps
    assert got == trajectory_model_from_vehicle(
        Remus100Vehicle(setup.vehicle.model.params, setup.vehicle.autopilot.gains),
        speed,
        setup.helm,
        rng=np.random.default_rng(0),
        horizon_s=setup.avoider.decision.horizon_s,
        dynamics_step_s=campaign.base.dynamics_step_s,
        control_interval_s=campaign.base.ping_interval_s,
    )
    assert got.turn_rate_rps < math.radians(7.0)
