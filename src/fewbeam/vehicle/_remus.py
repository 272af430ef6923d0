"""6-DOF REMUS 100-class torpedo AUV from Fossen's equations of motion.

References
----------
Fossen, T. I. (2021). *Handbook of Marine Craft Hydrodynamics and Motion Control*,
2nd ed. Wiley. doi:10.1002/9781119575016.
Allen, B., Vorus, W. S., Prestero, T. (2000). Propulsion system performance enhancements
on REMUS AUVs. OCEANS 2000. doi:10.1109/OCEANS.2000.882209.
Prestero, T. (2001). Verification of a six-degree of freedom simulation model for the
REMUS autonomous underwater vehicle. MSc thesis, MIT / WHOI.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from fewbeam.checks import is_finite_real
from fewbeam.errors import ConfigError, InputError
from fewbeam.rotation import rotation_body2ned_entries
from fewbeam.vehicle._remus_params import Remus100Controls, Remus100Params, check_controls
from fewbeam.vehicle._state import VehicleState, check_dt_s, wrap_angle_rad

__all__ = ["Remus100", "lamb_k_factors"]

FloatArray = npt.NDArray[np.float64]


def lamb_k_factors(length_m: float, diameter_m: float) -> tuple[float, float, float]:
    """Lamb's k-factors ``(k1, k2, k')`` of a prolate spheroid.

    With the eccentricity ``e = sqrt(1 − (b/a)²)``,
    ``α0 = 2(1 − e²)/e³ · (½ ln((1+e)/(1−e)) − e)``,
    ``β0 = 1/e² − (1 − e²)/(2e³) · ln((1+e)/(1−e))``,
    ``k1 = α0/(2 − α0)``, ``k2 = β0/(2 − β0)`` and
    ``k' = e⁴(β0 − α0) / ((2 − e²)(2e² − (2 − e²)(β0 − α0)))``
    (Lamb 1932; Imlay 1961; Fossen 2021, Sec. 8.4.2). The added masses are ``k1 m``
    (surge), ``k2 m`` (sway, heave) and ``k' Iy`` (pitch, yaw).

    Examples
    --------
    >>> [round(k, 4) for k in lamb_k_factors(1.6, 0.19)]
    [0.027, 0.9487, 0.8506]
    """
    a = 0.5 * length_m
    b = 0.5 * diameter_m
    e = math.sqrt(1.0 - (b / a) ** 2)
    log_term = math.log((1.0 + e) / (1.0 - e))
    alpha0 = 2.0 * (1.0 - e * e) / e**3 * (0.5 * log_term - e)
    beta0 = 1.0 / (e * e) - (1.0 - e * e) / (2.0 * e**3) * log_term
    k1 = alpha0 / (2.0 - alpha0)
    k2 = beta0 / (2.0 - beta0)
    db = beta0 - alpha0
    k_prime = e**4 * db / ((2.0 - e * e) * (2.0 * e * e - (2.0 - e * e) * db))
    return k1, k2, k_prime


def _skew(v: FloatArray) -> FloatArray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _crossflow_integrals(v: float, r: float, a: float) -> tuple[float, float]:
    """``∫ f|f| dx`` and ``∫ x f|f| dx`` over ``[−a, a]`` for ``f = v + r x``, in closed form."""
    if r == 0.0 or abs(r) * a < abs(v):
        # f keeps the sign of v over the hull: f|f| = sign(v) f², a polynomial.
        sgn = math.copysign(1.0, v) if v != 0.0 else 0.0
        a3 = a * a * a
        return sgn * (2.0 * a * v * v + 2.0 * r * r * a3 / 3.0), sgn * (4.0 * v * r * a3 / 3.0)
    # f changes sign on the hull: primitives |f|³/(3r) and x|f|³/(3r) − f³|f|/(12r²)
    fp = v + r * a
    fm = v - r * a
    cp = abs(fp) ** 3
    cm = abs(fm) ** 3
    i0 = (cp - cm) / (3.0 * r)
    i1 = a * (cp + cm) / (3.0 * r) - (fp**3 * abs(fp) - fm**3 * abs(fm)) / (12.0 * r * r)
    return i0, i1


class Remus100:
    """Six-degree-of-freedom REMUS 100-class AUV: ``M ν̇ + C(ν)ν + D(ν)ν + g(η) = τ``.

    Model (Fossen 2021; the vehicle equations of Sec. 8.4.2 with the REMUS 100 numbers of
    one release of Fossen's companion model, PythonVehicleSimulator commit c717e07,
    :class:`Remus100Params`):

    - Kinematics ``ṗ = R(Θ) v``, ``Θ̇ = T(Θ) ω`` with zyx Euler angles (Ch. 2).
    - Rigid-body inertia of a spheroid of mass m, ``Ix = 2/5 m b²``,
      ``Iy = Iz = 1/5 m (a² + b²)``, moved from the CG to the CO by
      ``M_RB = Hᵀ(r_bg) M_CG H(r_bg)`` (Ch. 3), and added mass
      ``M_A = diag(k1 m, k2 m, k2 m, r44 Ix, k' Iy, k' Iy)`` from Lamb's k-factors
      (:func:`lamb_k_factors`).
    - Coriolis–centripetal forces from the inertia matrices,
      ``C(ν)ν = [ν2 × a1; ν1 × a1 + ν2 × a2]`` with ``a1 = M11 ν1 + M12 ν2``,
      ``a2 = M21 ν1 + M22 ν2`` (Ch. 3, Thm. 3.2; Ch. 6 for C_A). As in the release, C_A
      keeps only its roll-rate forces (``Y = M_A33 w p``, ``Z = −M_A22 v p``) and its
      ``ν2 × a2`` moments: the added-mass surge force, the ``u r`` and ``u q`` sway and
      heave forces and the destabilising Munk moments (the ``ν1 × a1`` moments) are left
      out, because the model has no quadratic rotational damping to balance them.
    - Linear damping ``diag(M11/T_u, M22/T_v, M33/T_w, 2ζ_p ω_p M44, 2ζ_q ω_q M55,
      M66/T_r)``, with the surge and sway terms faded by ``exp(−3 U_r)`` so that the
      quadratic terms dominate at speed; ``ω_p, ω_q = sqrt(W (z_g − z_b)/M44, /M55)``.
    - Quadratic damping: hull lift and drag of a "wing" of span D and area 0.7 L D in the
      vertical plane (``C_L = C_Lα α``, ``C_Lα = π A/(1 + sqrt(1 + (A/2)²))``,
      ``C_D = C_D0 + C_L²/(π e_O A)``, Beard & McLain 2012, as used in Fossen 2021
      Sec. 8.4.2), and cross-flow drag by strip theory in sway and yaw
      (``Y = −½ρ D C_d ∫ |v + x r|(v + x r) dx`` and its moment, Ch. 6), integrated in
      closed form over ``crossflow_span_factor`` · L (the span of the release's strips).
    - Restoring forces of a submerged body, ``g(η)`` (Ch. 4), with W = m g and
      B = buoyancy_ratio · W.
    - Control forces: rudder ``Y_r = −½ρ U_h² A_r C_Lr δ_r`` at ``x_r = −L/2`` (moment
      ``N = x_r Y_r``, positive δ_r → starboard turn); stern planes
      ``Z_s = ½ρ U_v² A_s C_Ls δ_s`` at ``x_s = −L/2`` (moment ``M = −x_s Z_s``, positive
      δ_s → nose up; the release writes ``Z_s = −½ρ U_v² A_s C_Ls δ_s``, so its δ_s is
      our −δ_s); fin drag ``−½ρU²A C_L δ²``; propeller thrust
      ``T = ρ D⁴ K_T(J) |n| n`` with ``K_T`` linear in the advance ratio
      ``J = V_a/(n D)``, ``V_a = (1 − w) U``, delivered as ``(1 − t) T`` (Ch. 9), and its
      torque as a roll moment.
    - Actuators: first-order servos and shaft, saturated at the published limits.

    The state is integrated with RK4 at ``params.internal_step_s`` (control inputs held
    over each call). The model owns the actuator state (the actual fin angles and shaft
    speed), which starts at the trim for the first state's speed.

    Parameters
    ----------
    params
        Physical parameters.

    Examples
    --------
    >>> auv = Remus100()
    >>> s = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    >>> rpm = auv.trim_rpm(1.5)
    >>> s = auv.step(s, Remus100Controls(0.0, 0.0, rpm), 1.0)
    >>> abs(s.speed_mps - 1.5) < 0.01, abs(s.depth_m - 10.0) < 0.05
    (True, True)
    """

    def __init__(self, params: Remus100Params | None = None) -> None:
        if params is None:
            params = Remus100Params()
        if not isinstance(params, Remus100Params):
            raise ConfigError(f"Remus100: params must be Remus100Params, got {type(params)}")
        self.params = p = params
        a = 0.5 * p.length_m
        b = 0.5 * p.diameter_m
        self._a = a
        self._a_cf = 0.5 * p.crossflow_span_factor * p.length_m
        m = p.vehicle_mass_kg
        ix = 0.4 * m * b * b
        iy = 0.2 * m * (a * a + b * b)
        m_cg = np.diag([m, m, m, ix, iy, iy])
        h = np.eye(6)
        h[0:3, 3:6] = _skew(np.asarray(p.r_bg_m)).T
        self.rigid_body_mass = h.T @ m_cg @ h
        k1, k2, kp = lamb_k_factors(p.length_m, p.diameter_m)
        self.added_mass_diag = np.array([k1 * m, k2 * m, k2 * m, p.r44 * ix, kp * iy, kp * iy])
        self.mass_matrix = self.rigid_body_mass + np.diag(self.added_mass_diag)
        self._minv = np.linalg.inv(self.mass_matrix)
        self.weight_n = m * p.gravity_mps2
        self.buoyancy_n = p.buoyancy_ratio * self.weight_n
        mm = self.mass_matrix
        bg_minus_bb = p.r_bg_m[2] - p.r_bb_m[2]
        w_roll = math.sqrt(self.weight_n * bg_minus_bb / mm[3, 3])
        w_pitch = math.sqrt(self.weight_n * bg_minus_bb / mm[4, 4])
        self._d_lin = np.array(
            [
                mm[0, 0] / p.t_surge_s,
                mm[1, 1] / p.t_sway_s,
                mm[2, 2] / p.t_heave_s,
                mm[3, 3] * 2.0 * p.zeta_roll * w_roll,
                mm[4, 4] * 2.0 * p.zeta_pitch * w_pitch,
                mm[5, 5] / p.t_yaw_s,
            ]
        )
        self._s_hull = 0.7 * p.length_m * p.diameter_m
        self._cd0 = p.drag_coefficient * math.pi * b * b / self._s_hull
        self._aspect = p.diameter_m**2 / self._s_hull
        ar = self._aspect
        self._cl_alpha = math.pi * ar / (1.0 + math.sqrt(1.0 + (ar / 2.0) ** 2))
        self._mrb11 = self.rigid_body_mass[0:3, 0:3].copy()
        self._mrb12 = self.rigid_body_mass[0:3, 3:6].copy()
        self._mrb21 = self.rigid_body_mass[3:6, 0:3].copy()
        self._mrb22 = self.rigid_body_mass[3:6, 3:6].copy()
        self._actuators: FloatArray | None = None
        self._precompute()

    # -- actuator state -------------------------------------------------------------------

    @property
    def actuators(self) -> Remus100Controls | None:
        """The actual (lagged, saturated) fin angles and shaft speed, or ``None`` before use."""
        if self._actuators is None:
            return None
        return Remus100Controls(*(float(c) for c in self._actuators))

    def reset(self, actuators: Remus100Controls | None = None) -> None:
        """Set the actuator state (``None``: trim for the next state's speed)."""
        if actuators is None:
            self._actuators = None
            return
        c = check_controls(actuators)
        self._actuators = self._saturate(c)

    def _saturate(self, c: Remus100Controls) -> FloatArray:
        p = self.params
        lim = p.max_fin_rad
        return np.array(
            [
                min(max(c.rudder_rad, -lim), lim),
                min(max(c.stern_plane_rad, -lim), lim),
                min(max(c.propeller_rpm, -p.max_rpm), p.max_rpm),
            ]
        )

    # -- steady state ---------------------------------------------------------------------

    def thrust_n(self, rpm: float, speed_mps: float) -> float:
        """Propeller thrust delivered to the hull, ``(1 − t) T(n, U)`` (N)."""
        p = self.params
        n = rpm / 60.0
        d = p.prop_diameter_m
        if n > 0.0:
            va = p.wake_factor * speed_mps
            kt_slope = (p.kt_max - p.kt0) / p.ja_max
            t = p.rho_kgpm3 * d**4 * (p.kt0 * n * n + kt_slope * (va / d) * n)
        else:
            t = p.rho_kgpm3 * d**4 * p.kt0 * abs(n) * n
        return (1.0 - p.thrust_deduction) * t

    def surge_drag_n(self, speed_mps: float) -> float:
        """Resistance in straight and level flight at ``speed_mps`` (N, positive)."""
        p = self.params
        u = speed_mps
        hull = 0.5 * p.rho_kgpm3 * u * u * self._s_hull * self._cd0
        return hull + float(self._d_lin[0]) * math.exp(-3.0 * abs(u)) * u

    def trim_rpm(self, speed_mps: float) -> float:
        """Shaft speed (rpm) whose thrust balances the resistance at ``speed_mps``.

        Solves ``(1 − t) T(n, U) = X(U)`` for n (a quadratic in n), clipped to the rpm limit.

        Raises
        ------
        InputError
            The speed is negative or not finite.

        Examples
        --------
        >>> round(Remus100().trim_rpm(1.5))
        896
        """
        if not is_finite_real(speed_mps) or speed_mps < 0.0:
            raise InputError(f"trim_rpm: speed_mps must be finite and >= 0, got {speed_mps!r}")
        u = float(speed_mps)
        if u == 0.0:
            return 0.0
        p = self.params
        d = p.prop_diameter_m
        coef = (1.0 - p.thrust_deduction) * p.rho_kgpm3 * d**4
        qa = coef * p.kt0
        qb = coef * (p.kt_max - p.kt0) / p.ja_max * p.wake_factor * u / d
        qc = -self.surge_drag_n(u)
        n_rps = (-qb + math.sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa)
        return min(60.0 * n_rps, p.max_rpm)

    # -- dynamics -------------------------------------------------------------------------

    def _precompute(self) -> None:
        """Scalar constants of the right-hand side (the hot loop works on Python floats)."""
        p = self.params
        rho = p.rho_kgpm3
        dp = p.prop_diameter_m
        self._mrb_l: list[list[float]] = self.rigid_body_mass.tolist()
        self._minv_l: list[list[float]] = self._minv.tolist()
        self._am_l: list[float] = self.added_mass_diag.tolist()
        self._dlin_l: list[float] = self._d_lin.tolist()
        self._k_cf = 0.5 * rho * p.diameter_m * p.crossflow_cd
        self._q_hull = 0.5 * rho * self._s_hull
        self._induced = 1.0 / (math.pi * p.oswald_efficiency * self._aspect)
        self._lift_r = 0.5 * rho * p.rudder_area_m2 * p.rudder_cl
        self._lift_s = 0.5 * rho * p.stern_area_m2 * p.stern_cl
        self._t0 = (1.0 - p.thrust_deduction) * rho * dp**4 * p.kt0
        self._t1 = (1.0 - p.thrust_deduction) * rho * dp**4 * (p.kt_max - p.kt0) / p.ja_max
        self._q0 = p.prop_torque_scale * rho * dp**5 * p.kq0
        self._q1 = p.prop_torque_scale * rho * dp**5 * (p.kq_max - p.kq0) / p.ja_max
        self._va_over_d = p.wake_factor / dp
        w, b = self.weight_n, self.buoyancy_n
        xg, yg, zg = p.r_bg_m
        xb, yb, zb = p.r_bb_m
        self._w_minus_b = w - b
        self._mx = xg * w - xb * b
        self._my = yg * w - yb * b
        self._mz = zg * w - zb * b

    def _rhs(self, y: FloatArray, cmd: FloatArray) -> FloatArray:
        """Time derivative of ``y = [η (6), ν (6), δ_r, δ_s, n]`` for commanded ``cmd``."""
        _, _, _, phi, theta, psi, u, v, w, pr, qr, rr, d_r, d_s, n_rpm = y.tolist()
        cf, sf = math.cos(phi), math.sin(phi)
        ct, st = math.cos(theta), math.sin(theta)
        cp, sp = math.cos(psi), math.sin(psi)
        # Kinematics (Fossen 2021, Ch. 2): ṗ = R_b^n(Θ) v, Θ̇ = T(Θ) ω
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation_body2ned_entries(
            cf, sf, ct, st, cp, sp
        )
        xd = r00 * u + r01 * v + r02 * w
        yd = r10 * u + r11 * v + r12 * w
        zd = r20 * u + r21 * v + r22 * w
        tt = st / ct
        phid = pr + sf * tt * qr + cf * tt * rr
        thetad = cf * qr - sf * rr
        psid = (sf * qr + cf * rr) / ct
        # Coriolis-centripetal forces (Fossen 2021, Thm. 3.2): rigid body, and added mass
        # without the Munk moments
        mrb = self._mrb_l
        rb1x, rb1y, rb1z, a2x, a2y, a2z = (
            m[0] * u + m[1] * v + m[2] * w + m[3] * pr + m[4] * qr + m[5] * rr for m in mrb
        )
        am = self._am_l
        a2x += am[3] * pr
        a2y += am[4] * qr
        a2z += am[5] * rr
        c0 = qr * rb1z - rr * rb1y
        c1 = rr * rb1x - pr * (rb1z + am[2] * w)
        c2 = pr * (rb1y + am[1] * v) - qr * rb1x
        c3 = (v * rb1z - w * rb1y) + (qr * a2z - rr * a2y)
        c4 = (w * rb1x - u * rb1z) + (rr * a2x - pr * a2z)
        c5 = (u * rb1y - v * rb1x) + (pr * a2y - qr * a2x)
        # Linear damping, faded at speed in surge and sway
        speed = math.sqrt(u * u + v * v + w * w)
        fade = math.exp(-3.0 * speed)
        dl = self._dlin_l
        d0 = dl[0] * fade * u
        d1 = dl[1] * fade * v
        d2 = dl[2] * w
        d3 = dl[3] * pr
        d4 = dl[4] * qr
        d5 = dl[5] * rr
        # Hull lift and drag (vertical plane) and cross-flow drag
        alpha = math.atan2(w, u)
        ca, sa = math.cos(alpha), math.sin(alpha)
        q_dyn = self._q_hull * speed * speed
        cl = self._cl_alpha * alpha
        f_drag = q_dyn * (self._cd0 + cl * cl * self._induced)
        f_lift = q_dyn * cl
        x_ld = -ca * f_drag + sa * f_lift
        z_ld = -sa * f_drag - ca * f_lift
        iy0, iy1 = _crossflow_integrals(v, rr, self._a_cf)
        k_cf = self._k_cf
        # Restoring forces (Fossen 2021, Ch. 4)
        wb = self._w_minus_b
        mx, my, mz = self._mx, self._my, self._mz
        r0 = wb * st
        r1 = -wb * ct * sf
        r2 = -wb * ct * cf
        r3 = -my * ct * cf + mz * ct * sf
        r4 = mz * st + mx * ct * cf
        r5 = -mx * ct * sf - my * st
        # Control surfaces and propeller
        x_fin = -self._a
        lift_r = self._lift_r * (u * u + v * v)
        lift_s = self._lift_s * (u * u + w * w)
        y_r = -lift_r * d_r
        z_s = lift_s * d_s
        x_fins = -lift_r * d_r * d_r - lift_s * d_s * d_s
        n_rps = n_rpm / 60.0
        if n_rps > 0.0:
            j_term = self._va_over_d * speed * n_rps
            thrust = self._t0 * n_rps * n_rps + self._t1 * j_term
            torque = self._q0 * n_rps * n_rps + self._q1 * j_term
        else:
            thrust = self._t0 * -n_rps * n_rps
            torque = self._q0 * -n_rps * n_rps
        tau = (
            thrust + x_fins + x_ld - c0 - d0 - r0,
            y_r - k_cf * iy0 - c1 - d1 - r1,
            z_s + z_ld - c2 - d2 - r2,
            torque - c3 - d3 - r3,
            -x_fin * z_s - c4 - d4 - r4,
            x_fin * y_r - k_cf * iy1 - c5 - d5 - r5,
        )
        mi = self._minv_l
        t0, t1, t2, t3, t4, t5 = tau
        nud = [m[0] * t0 + m[1] * t1 + m[2] * t2 + m[3] * t3 + m[4] * t4 + m[5] * t5 for m in mi]
        p = self.params
        c_r, c_s, c_n = cmd.tolist()
        return np.array(
            [
                xd,
                yd,
                zd,
                phid,
                thetad,
                psid,
                *nud,
                (c_r - d_r) / p.t_fin_s,
                (c_s - d_s) / p.t_fin_s,
                (c_n - n_rpm) / p.t_rpm_s,
            ]
        )

    def _pack(self, state: VehicleState) -> FloatArray:
        if self._actuators is None:
            u = max(float(state.velocity_body_mps[0]), 0.0)
            self._actuators = np.array([0.0, 0.0, self.trim_rpm(u)])
        y = np.empty(15)
        y[0:3] = state.position_ned_m
        y[3:6] = state.euler_rad
        y[6:9] = state.velocity_body_mps
        y[9:12] = state.rates_body_rps
        y[12:15] = self._actuators
        return y

    def _rk4(self, y: FloatArray, cmd: FloatArray, h: float) -> FloatArray:
        k1 = self._rhs(y, cmd)
        k2 = self._rhs(y + 0.5 * h * k1, cmd)
        k3 = self._rhs(y + 0.5 * h * k2, cmd)
        k4 = self._rhs(y + h * k3, cmd)
        out: FloatArray = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return out

    def _unpack(self, y: FloatArray, t_s: float) -> VehicleState:
        if not np.all(np.isfinite(y)) or abs(float(y[4])) >= 0.5 * math.pi:
            raise InputError(
                "Remus100.step: the integration diverged (non-finite state or pitch at ±90°); "
                "use a smaller internal_step_s or check the controls"
            )
        self._actuators = y[12:15].copy()
        euler = y[3:6].copy()
        euler[0] = wrap_angle_rad(float(euler[0]))
        euler[2] = wrap_angle_rad(float(euler[2]))
        return VehicleState(
            t_s=t_s,
            position_ned_m=y[0:3].copy(),
            euler_rad=euler,
            velocity_body_mps=y[6:9].copy(),
            rates_body_rps=y[9:12].copy(),
        )

    def step(self, state: VehicleState, controls: Remus100Controls, dt_s: float) -> VehicleState:
        """Advance ``state`` by ``dt_s`` with the commanded ``controls`` held constant.

        Parameters
        ----------
        state
            Current state.
        controls
            Commanded rudder, stern-plane angle and shaft speed (saturated to the limits);
            the actuators follow them with their first-order lags.
        dt_s
            Time step (s, > 0), integrated in RK4 sub-steps of at most
            ``params.internal_step_s``.

        Returns
        -------
        VehicleState

        Raises
        ------
        InputError
            A bad ``dt_s`` or argument type, or a diverged integration.
        """
        dt = check_dt_s(dt_s)
        if not isinstance(state, VehicleState):
            raise InputError(f"step: state must be VehicleState, got {type(state).__name__}")
        cmd = self._saturate(check_controls(controls))
        n_sub = max(1, math.ceil(dt / self.params.internal_step_s - 1e-9))
        h = dt / n_sub
        y = self._pack(state)
        for _ in range(n_sub):
            y = self._rk4(y, cmd, h)
        return self._unpack(y, state.t_s + dt)
