"""Stochastic trajectories: determinism, directions, lag, caps, authority, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam.decision import ACTIONS, TrajectoryEnsemble, TrajectoryModel
from fewbeam.errors import ConfigError, InputError


def _ens(seed: int = 0, n: int = 8, model: TrajectoryModel | None = None) -> TrajectoryEnsemble:
    return TrajectoryEnsemble.sample(
        model or TrajectoryModel(), ACTIONS, n, np.random.default_rng(seed)
    )


def test_sampling_is_deterministic_per_seed() -> None:
    a = _ens(3).at_speed(1.5, horizon_s=10.0, step_m=0.1)
    b = _ens(3).at_speed(1.5, horizon_s=10.0, step_m=0.1)
    c = _ens(4).at_speed(1.5, horizon_s=10.0, step_m=0.1)
    np.testing.assert_array_equal(a.points_m, b.points_m)
    np.testing.assert_array_equal(a.final_yaw_rad, b.final_yaw_rad)
    assert not np.array_equal(a.points_m, c.points_m)


def test_directions_follow_the_conventions() -> None:
    ts = _ens().at_speed(1.5, horizon_s=10.0, step_m=0.1)
    end = {a: ts.points(a)[:, -1, :] for a in ACTIONS}
    k = {a: i for i, a in enumerate(ACTIONS)}
    assert np.all(end["left"][:, 1] < -1.0)
    assert np.all(ts.final_yaw_rad[k["left"]] < 0)
    assert np.all(end["right"][:, 1] > 1.0)
    assert np.all(ts.final_yaw_rad[k["right"]] > 0)
    # up is nose up: towards -z (body z is down)
    assert np.all(end["up"][:, 2] < -1.0)
    assert np.all(ts.final_pitch_rad[k["up"]] > 0)
    assert np.all(end["down"][:, 2] > 1.0)
    assert np.all(ts.final_pitch_rad[k["down"]] < 0)
    # the nominal straight trajectory (index 0) runs along +x at the nominal speed
    np.testing.assert_allclose(end["straight"][0], [15.0, 0.0, 0.0], atol=1e-9)


def test_nominal_turn_matches_first_order_lag() -> None:
    m = TrajectoryModel()
    ts = _ens(model=m).at_speed(1.5, horizon_s=8.0, step_m=0.05)
    T, tau = 8.0, m.yaw_tau_s
    expected = m.turn_rate_rps * (T - tau * (1.0 - math.exp(-T / tau)))
    assert ts.final_yaw_rad[ACTIONS.index("right"), 0] == pytest.approx(expected, rel=1e-12)
    # pitch approaches its command with time constant pitch_tau_s (no rate cap active here)
    expected_pitch = m.pitch_rad * (1.0 - math.exp(-T / m.pitch_tau_s))
    assert ts.final_pitch_rad[ACTIONS.index("up"), 0] == pytest.approx(expected_pitch, rel=1e-9)


def test_turn_rate_is_capped_by_minimum_turning_radius() -> None:
    m = TrajectoryModel(min_turn_radius_m=20.0)
    ts = _ens(model=m).at_speed(1.0, horizon_s=10.0, step_m=0.05)
    u = 1.0 * _ens(model=m).speed_factor
    cap = u / 20.0
    assert np.all(np.abs(ts.final_yaw_rad) <= cap * 10.0 + 1e-12)
    # the nominal right turn then follows a circle of radius >= R_min: its lateral offset
    # after 10 m of path is at most that of a 20 m circle
    y_end = ts.points("right")[0, -1, 1]
    assert y_end <= 20.0 * (1.0 - math.cos(10.0 / 20.0)) + 1e-6


def test_commands_have_no_effect_below_minimum_control_speed() -> None:
    m = TrajectoryModel(min_control_speed_mps=0.3, full_control_speed_mps=0.6)
    ts = _ens(model=m).at_speed(0.2, horizon_s=10.0, step_m=0.05)
    for a in ("left", "right", "up", "down"):
        np.testing.assert_allclose(ts.points(a)[0], ts.points("straight")[0], atol=1e-12)
    half = _ens(model=m).at_speed(0.45, horizon_s=10.0, step_m=0.05)
    assert float(m.authority(0.45)) == pytest.approx(0.5)
    full_rate = min(m.turn_rate_rps, 0.45 / m.min_turn_radius_m)
    assert half.final_yaw_rad[ACTIONS.index("right"), 0] < full_rate * 10.0


@settings(max_examples=25, deadline=None)
@given(
    speed=st.floats(0.0, 2.5),
    horizon=st.floats(1.0, 15.0),
    step=st.floats(0.05, 0.3),
    seed=st.integers(0, 2**32 - 1),
)
def test_samples_are_finite_and_dense(speed: float, horizon: float, step: float, seed: int) -> None:
    ts = _ens(seed, n=4).at_speed(speed, horizon_s=horizon, step_m=step)
    assert np.all(np.isfinite(ts.points_m))
    gaps = np.linalg.norm(np.diff(ts.points_m, axis=2), axis=-1)
    assert gaps.max() <= step * (1.0 + 1e-9)
    assert ts.t_s[0] == 0.0
    assert ts.t_s[-1] == pytest.approx(horizon)
    # the path length is the speed times the horizon, trajectory by trajectory
    length = gaps.sum(axis=2)
    np.testing.assert_allclose(
        length, speed * _ens(seed, n=4).speed_factor * horizon, rtol=1e-9, atol=1e-12
    )


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"turn_rate_std_rps": -0.1}, "trajectory_model.turn_rate_std_rps: must be >= 0"),
        ({"yaw_tau_s": 0.0}, "trajectory_model.yaw_tau_s: must be > 0"),
        ({"min_turn_radius_m": math.nan}, "trajectory_model.min_turn_radius_m: must be a finite"),
        ({"pitch_rad": math.radians(70.0)}, "trajectory_model.pitch_rad: must be below 60 deg"),
        (
            {"min_control_speed_mps": 0.5, "full_control_speed_mps": 0.4},
            "trajectory_model.full_control_speed_mps: must exceed min_control_speed_mps",
        ),
    ],
)
def test_model_errors(kwargs: dict[str, float], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        TrajectoryModel(**kwargs)


def test_ensemble_errors() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(ConfigError, match="unknown action"):
        TrajectoryEnsemble.sample(TrajectoryModel(), ("straight", "back"), 3, rng)
    with pytest.raises(ConfigError, match="n_trajectories: must be >= 1"):
        TrajectoryEnsemble.sample(TrajectoryModel(), ("straight",), 0, rng)
    ts = _ens().at_speed(1.0, horizon_s=2.0, step_m=0.1)
    with pytest.raises(InputError, match="unknown action 'back'"):
        ts.points("back")
