"""Remus100: published figures, sign conventions, energy, a slow matrix oracle, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from fewbeam.errors import ConfigError, InputError
from fewbeam.vehicle import (
    Remus100,
    Remus100Controls,
    Remus100Params,
    VehicleState,
    lamb_k_factors,
)
from fewbeam.vehicle._remus import _crossflow_integrals


def _run(
    auv: Remus100, state: VehicleState, controls: Remus100Controls, duration_s: float
) -> list[VehicleState]:
    out = [state]
    for _ in range(round(duration_s / 0.1)):
        out.append(auv.step(out[-1], controls, 0.1))
    return out


def _lamb_alpha_beta_by_quadrature(a: float, b: float) -> tuple[float, float]:
    """Lamb's (1932, Art. 114) integrals of an ellipsoid, semi-axes a > b = c, by quadrature."""
    alpha0 = quad(lambda lam: a * b * b / ((a * a + lam) ** 1.5 * (b * b + lam)), 0, np.inf)[0]
    beta0 = quad(lambda lam: a * b * b / ((a * a + lam) ** 0.5 * (b * b + lam) ** 2), 0, np.inf)[0]
    return alpha0, beta0


@pytest.mark.parametrize("l_over_d", [1.5, 2.0, 4.0, 8.42, 20.0])
def test_lamb_k_factors_match_lamb_integrals(l_over_d: float) -> None:
    alpha0, beta0 = _lamb_alpha_beta_by_quadrature(l_over_d / 2, 0.5)
    k1, k2, kp = lamb_k_factors(l_over_d, 1.0)
    assert k1 == pytest.approx(alpha0 / (2 - alpha0), rel=1e-7)
    assert k2 == pytest.approx(beta0 / (2 - beta0), rel=1e-7)
    assert 0.0 < kp < 1.0


def test_lamb_k_factors_limits() -> None:
    # a sphere: k1 = k2 = 1/2, k' = 0; a slender body: k1 -> 0, k2 -> 1, k' -> 1
    k1, k2, kp = lamb_k_factors(1.0001, 1.0)
    assert (k1, k2, kp) == pytest.approx((0.5, 0.5, 0.0), abs=1e-3)
    k1, k2, kp = lamb_k_factors(1000.0, 1.0)
    assert (k1, k2, kp) == pytest.approx((0.0, 1.0, 1.0), abs=1e-3)


def test_mass_properties() -> None:
    auv = Remus100()
    # displaced mass of the 1.6 m x 0.19 m spheroid (Fossen quotes 31.9 kg for the vehicle)
    assert auv.params.vehicle_mass_kg == pytest.approx(31.03, abs=0.01)
    m = auv.mass_matrix
    np.testing.assert_allclose(m, m.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(m) > 0.0)
    # CG 2 cm below the CO couples surge and pitch: M_RB[0, 4] = m z_g
    assert auv.rigid_body_mass[0, 4] == pytest.approx(31.03 * 0.02, abs=1e-3)


def test_trim_holds_depth_and_speed_at_cruise() -> None:
    auv = Remus100()
    s0 = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    states = _run(auv, s0, Remus100Controls(0.0, 0.0, auv.trim_rpm(1.5)), 30.0)
    depths = np.array([s.depth_m for s in states])
    assert np.abs(depths - 10.0).max() < 0.05
    assert states[-1].speed_mps == pytest.approx(1.5, rel=5e-3)
    assert abs(states[-1].heading_rad) < math.radians(1.0)


def test_published_top_speed_at_1525_rpm() -> None:
    # Fossen's REMUS 100: 2.5 m/s at the maximum of 1525 rpm in still water
    auv = Remus100()
    s0 = VehicleState.initial([0, 0, 10], 0.0, 2.0)
    auv.reset(Remus100Controls(0.0, 0.0, 1525.0))
    states = _run(auv, s0, Remus100Controls(0.0, 0.0, 1525.0), 40.0)
    assert states[-1].speed_mps == pytest.approx(2.5, rel=0.05)
    assert auv.trim_rpm(2.5) == pytest.approx(1525.0, rel=0.05)


def test_cruise_rpm_for_1p5_mps() -> None:
    # the model needs ~900 rpm for 1.5 m/s (thrust ~ drag ~ U^2: 1525 rpm * 1.5 / 2.5 = 915)
    assert Remus100().trim_rpm(1.5) == pytest.approx(1525.0 * 1.5 / 2.5, rel=0.05)


def test_positive_rudder_turns_to_starboard() -> None:
    auv = Remus100()
    s0 = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    rpm = auv.trim_rpm(1.5)
    states = _run(auv, s0, Remus100Controls(math.radians(10.0), 0.0, rpm), 30.0)
    rates = np.array([s.yaw_rate_rps for s in states[50:]])
    assert np.all(rates > 0.0)
    assert np.ptp(rates[-50:]) < 0.05 * rates[-1]  # steady turn
    assert states[-1].position_ned_m[1] > 5.0  # moved east of a north-going start
    negative = _run(Remus100(), s0, Remus100Controls(math.radians(-10.0), 0.0, rpm), 10.0)
    assert negative[-1].yaw_rate_rps < 0.0


def test_positive_stern_plane_pitches_nose_up_and_climbs() -> None:
    auv = Remus100()
    s0 = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    states = _run(auv, s0, Remus100Controls(0.0, math.radians(5.0), auv.trim_rpm(1.5)), 10.0)
    assert states[10].rates_body_rps[1] > 0.0
    assert states[-1].pitch_rad > math.radians(2.0)
    assert states[-1].depth_m < 10.0 - 0.5


def test_without_thrust_the_vehicle_decelerates_and_loses_energy() -> None:
    auv = Remus100()
    auv.reset(Remus100Controls(0.0, 0.0, 0.0))
    s0 = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    states = _run(auv, s0, Remus100Controls(0.0, 0.0, 0.0), 20.0)
    speeds = np.array([s.speed_mps for s in states])
    assert np.all(np.diff(speeds) < 0.0)
    assert speeds[-1] < 0.6
    nu = [np.concatenate([s.velocity_body_mps, s.rates_body_rps]) for s in states]
    energy = np.array([0.5 * v @ auv.mass_matrix @ v for v in nu])
    assert np.all(np.diff(energy) < 0.0)


def test_controls_saturate_at_published_limits() -> None:
    auv = Remus100()
    s0 = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    _run(auv, s0, Remus100Controls(1.0, -1.0, 5000.0), 10.0)
    act = auv.actuators
    assert act is not None
    assert act.rudder_rad == pytest.approx(math.radians(15.0), abs=1e-9)
    assert act.stern_plane_rad == pytest.approx(-math.radians(15.0), abs=1e-9)
    assert act.propeller_rpm <= 1525.0 + 1e-9
    assert act.propeller_rpm > 1500.0


def test_same_inputs_same_trajectory() -> None:
    s0 = VehicleState.initial([0, 0, 10], 0.3, 1.5)
    c = Remus100Controls(0.1, -0.05, 1000.0)
    a = _run(Remus100(), s0, c, 5.0)[-1]
    b = _run(Remus100(), s0, c, 5.0)[-1]
    np.testing.assert_array_equal(a.position_ned_m, b.position_ned_m)
    np.testing.assert_array_equal(a.euler_rad, b.euler_rad)


@pytest.mark.parametrize(
    ("v", "r"), [(0.3, 0.0), (0.3, 0.1), (0.05, 0.4), (-0.2, 0.3), (0.0, -0.5), (0.0, 0.0)]
)
def test_crossflow_integrals_match_quadrature(v: float, r: float) -> None:
    a = 0.8
    x = (np.arange(20000) + 0.5) / 20000 * 2 * a - a
    f = v + r * x
    dx = 2 * a / x.size
    i0, i1 = _crossflow_integrals(v, r, a)
    assert i0 == pytest.approx(float(np.sum(f * np.abs(f)) * dx), rel=1e-6, abs=1e-12)
    assert i1 == pytest.approx(float(np.sum(x * f * np.abs(f)) * dx), rel=1e-6, abs=1e-12)


@pytest.mark.parametrize(
    ("v", "r"), [(0.3, 0.0), (0.3, 0.1), (0.05, 0.4), (-0.2, 0.3), (0.0, -0.5)]
)
def test_crossflow_over_the_release_span_matches_its_21_strips(v: float, r: float) -> None:
    # The release sums 21 stations, x = -L/2 ... L/2 in steps of L/20, each a strip L/20
    # wide: the midpoint rule over 1.05 L. Our closed form over that span agrees within
    # 0.1 % (force) and 0.5 % (moment); over the hull length alone it is 5-17 % weaker.
    a = 0.8
    x = np.linspace(-a, a, 21)
    f = v + r * x
    dx = 2 * a / 20
    strips = (float(np.sum(f * np.abs(f)) * dx), float(np.sum(x * f * np.abs(f)) * dx))
    p = Remus100Params()
    got = _crossflow_integrals(v, r, 0.5 * p.crossflow_span_factor * p.length_m)
    assert got == pytest.approx(strips, rel=5e-3, abs=1e-12)


# -- a slow, matrix-form oracle of the equations of motion ---------------------------------


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]], dtype=float)


def _coriolis(m: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """Fossen (2021) Thm 3.2: C(ν) from a symmetric inertia matrix, as a 6 x 6 matrix."""
    a1 = m[:3, :3] @ nu[:3] + m[:3, 3:] @ nu[3:]
    a2 = m[3:, :3] @ nu[:3] + m[3:, 3:] @ nu[3:]
    c = np.zeros((6, 6))
    c[:3, 3:] = -_skew(a1)
    c[3:, :3] = -_skew(a1)
    c[3:, 3:] = -_skew(a2)
    return c


def _oracle_rhs(auv: Remus100, y: np.ndarray, cmd: np.ndarray) -> np.ndarray:
    p = auv.params
    rho = p.rho_kgpm3
    phi, theta, psi = y[3:6]
    nu = y[6:12]
    u, v, w, _, _, rr = nu
    d_r, d_s, n_rpm = y[12:15]
    a = p.length_m / 2
    rot = np.array(
        [
            [
                math.cos(psi) * math.cos(theta),
                -math.sin(psi) * math.cos(phi) + math.cos(psi) * math.sin(theta) * math.sin(phi),
                math.sin(psi) * math.sin(phi) + math.cos(psi) * math.cos(phi) * math.sin(theta),
            ],
            [
                math.sin(psi) * math.cos(theta),
                math.cos(psi) * math.cos(phi) + math.sin(phi) * math.sin(theta) * math.sin(psi),
                -math.cos(psi) * math.sin(phi) + math.sin(theta) * math.sin(psi) * math.cos(phi),
            ],
            [-math.sin(theta), math.cos(theta) * math.sin(phi), math.cos(theta) * math.cos(phi)],
        ]
    )
    tmat = np.array(
        [
            [1, math.sin(phi) * math.tan(theta), math.cos(phi) * math.tan(theta)],
            [0, math.cos(phi), -math.sin(phi)],
            [0, math.sin(phi) / math.cos(theta), math.cos(phi) / math.cos(theta)],
        ]
    )
    ma = np.diag(auv.added_mass_diag)
    c_a = _coriolis(ma, nu)
    # as in the release: no added-mass surge force, no u r / u q added-mass sway and heave
    # forces, no Munk moments in pitch and yaw
    for i, j in ((4, 0), (0, 4), (4, 2), (2, 4), (5, 0), (0, 5), (5, 1), (1, 5)):
        c_a[i, j] = 0.0
    c = _coriolis(auv.rigid_body_mass, nu) + c_a
    m = auv.mass_matrix
    speed = float(np.linalg.norm(nu[:3]))
    b = p.diameter_m / 2
    w_roll = math.sqrt(auv.weight_n * 0.02 / m[3, 3])
    w_pitch = math.sqrt(auv.weight_n * 0.02 / m[4, 4])
    fade = math.exp(-3 * speed)
    dmat = np.diag(
        [
            m[0, 0] / 20 * fade,
            m[1, 1] / 20 * fade,
            m[2, 2] / 20,
            m[3, 3] * 2 * 0.3 * w_roll,
            m[4, 4] * 2 * 0.8 * w_pitch,
            m[5, 5] / 1,
        ]
    )
    s_area = 0.7 * p.length_m * p.diameter_m
    cd0 = 0.42 * math.pi * b**2 / s_area
    ar = p.diameter_m**2 / s_area
    alpha = math.atan2(w, u)
    cl = math.pi * ar / (1 + math.sqrt(1 + (ar / 2) ** 2)) * alpha
    cd = cd0 + cl**2 / (math.pi * 0.7 * ar)
    fd = 0.5 * rho * speed**2 * s_area * cd
    fl = 0.5 * rho * speed**2 * s_area * cl
    tau_ld = np.array(
        [
            -math.cos(alpha) * fd + math.sin(alpha) * fl,
            0,
            -math.sin(alpha) * fd - math.cos(alpha) * fl,
            0,
            0,
            0,
        ]
    )
    a_cf = 1.05 * a  # the release's strips reach half a strip past each end
    xs = (np.arange(4000) + 0.5) / 4000 * 2 * a_cf - a_cf
    dx = 2 * a_cf / xs.size
    k = 0.5 * rho * p.diameter_m * 1.1977
    fy = v + rr * xs
    tau_cf = np.array(
        [
            0.0,
            -k * np.sum(fy * np.abs(fy)) * dx,
            0.0,
            0.0,
            0.0,
            -k * np.sum(xs * fy * np.abs(fy)) * dx,
        ]
    )
    wt = auv.weight_n
    zg = 0.02
    g = np.array(
        [0, 0, 0, zg * wt * math.cos(theta) * math.sin(phi), zg * wt * math.sin(theta), 0.0]
    )
    fin_area = 2 * 0.00665
    lr = 0.5 * rho * (u * u + v * v) * fin_area * 0.5
    ls = 0.5 * rho * (u * u + w * w) * fin_area * 0.7
    n = n_rpm / 60
    dp = p.prop_diameter_m
    va = 0.944 * speed
    thrust = rho * dp**4 * (0.4566 * n * n + (0.1798 - 0.4566) / 0.6632 * va / dp * n)
    torque = rho * dp**5 * (0.0700 * n * n + (0.0312 - 0.0700) / 0.6632 * va / dp * n)
    d_s_release = -d_s  # the release's positive stern plane pitches nose down
    force = np.array([-lr * d_r * d_r - ls * d_s * d_s, -lr * d_r, -ls * d_s_release])
    r_fin = np.array([-a, 0.0, 0.0])
    tau_fin = np.concatenate([force, np.cross(r_fin, force)])
    tau_prop = np.array([0.9 * thrust, 0, 0, 0.1 * torque, 0, 0])
    tau = tau_ld + tau_cf + tau_fin + tau_prop - c @ nu - dmat @ nu - g
    out = np.empty(15)
    out[:3] = rot @ nu[:3]
    out[3:6] = tmat @ nu[3:]
    out[6:12] = np.linalg.solve(m, tau)
    out[12:14] = (cmd[:2] - y[12:14]) / 0.1
    out[14] = (cmd[2] - n_rpm) / 1.0
    return out


def test_equations_of_motion_match_a_slow_matrix_oracle() -> None:
    auv = Remus100()
    rng = np.random.default_rng(3)
    for _ in range(25):
        y = np.concatenate(
            [
                rng.normal(0, 10, 3),
                rng.uniform(-0.5, 0.5, 3),
                [rng.uniform(0.3, 2.5)],
                rng.normal(0, 0.15, 2),
                rng.normal(0, 0.1, 3),
                rng.uniform(-0.5, 0.5, 2),
                [rng.uniform(100, 1500)],
            ]
        )
        cmd = np.array([0.1, -0.2, 900.0])
        np.testing.assert_allclose(auv._rhs(y, cmd), _oracle_rhs(auv, y, cmd), rtol=1e-6, atol=1e-7)


# -- errors --------------------------------------------------------------------------------


def test_bad_length() -> None:
    with pytest.raises(ConfigError, match="length_m must be finite and > 0"):
        Remus100Params(length_m=-1.0)


def test_diameter_larger_than_length() -> None:
    with pytest.raises(ConfigError, match="diameter_m must be smaller than length_m"):
        Remus100Params(diameter_m=2.0)


def test_cg_above_cb() -> None:
    with pytest.raises(ConfigError, match="the CG must lie below the CB"):
        Remus100Params(r_bg_m=(0.0, 0.0, -0.01))


def test_bad_cg_vector() -> None:
    with pytest.raises(ConfigError, match="r_bb_m must be three finite numbers"):
        Remus100Params(r_bb_m=(0.0, math.nan, 0.0))


def test_thrust_deduction_below_one() -> None:
    with pytest.raises(ConfigError, match="thrust_deduction must be < 1"):
        Remus100Params(thrust_deduction=1.0)


def test_params_type_checked() -> None:
    with pytest.raises(ConfigError, match="params must be Remus100Params"):
        Remus100(object())  # type: ignore[arg-type]


def test_nan_control() -> None:
    with pytest.raises(InputError, match="rudder_rad must be finite"):
        Remus100Controls(math.nan, 0.0, 0.0)


def test_controls_type_checked() -> None:
    s0 = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    with pytest.raises(InputError, match="controls must be Remus100Controls"):
        Remus100().step(s0, (0.0, 0.0, 0.0), 0.1)  # type: ignore[arg-type]


def test_negative_dt() -> None:
    s0 = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    with pytest.raises(InputError, match="dt_s must be finite and > 0"):
        Remus100().step(s0, Remus100Controls(0.0, 0.0, 0.0), -0.1)


def test_negative_trim_speed() -> None:
    with pytest.raises(InputError, match="speed_mps must be finite and >= 0"):
        Remus100().trim_rpm(-1.0)


def test_divergence_is_reported() -> None:
    auv = Remus100(Remus100Params(internal_step_s=5.0))
    s0 = VehicleState(0.0, [0, 0, 10], [1.0, 0, 0], [2.0, 1.0, 1.0], [3.0, 0, 0])
    with pytest.raises(InputError, match="the integration diverged"):
        auv.step(s0, Remus100Controls(0.5, 0.5, 1525.0), 5.0)
