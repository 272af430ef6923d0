"""First-order response fits shared by the trajectory-model derivation and the record fit.

A turn is fitted on the course angle ``χ(t)`` to ``r_c (t − τ (1 − e^{−t/τ})) + r_0 τ
(1 − e^{−t/τ})`` (the integral of a first-order yaw rate from ``r_0`` towards ``r_c``):
for each ``τ`` the least-squares ``r_c`` is closed form, and ``τ`` minimises the squared
error. A climb is fitted on the flight-path angle with the decision's own rate-capped pitch
recursion (:meth:`fewbeam.decision.TrajectoryEnsemble.at_speed`), by least squares on
``(θ_c, τ)``. Inputs are trusted (validated by the public callers).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.optimize import least_squares, minimize_scalar

__all__ = [
    "MAX_PITCH_RAD",
    "Segment",
    "fit_pitch",
    "fit_yaw",
    "peak_rate_rps",
    "pitch_command",
    "pitch_curve",
]

FloatArray = npt.NDArray[np.float64]

#: Search bounds of the lags (s).
TAU_BOUNDS_S = (0.01, 30.0)
#: Largest pitch command a fit may return (the decision rejects 60 deg and more).
MAX_PITCH_RAD = math.radians(59.0)


@dataclass(frozen=True, eq=False)
class Segment:
    """One held action: times from 0, an angle relative to its start, the start rate."""

    t_s: FloatArray
    angle_rad: FloatArray
    rate0_rps: float = 0.0


def lag_s(t: FloatArray, tau: float) -> FloatArray:
    """``τ (1 − e^{−t/τ})``: the integral of ``e^{−t/τ}``."""
    out: FloatArray = tau * -np.expm1(-t / tau)
    return out


def _yaw_rates(segments: Sequence[Segment], tau: float) -> tuple[float, FloatArray, float]:
    """Pooled and per-segment least-squares ``r_c`` for a given ``τ``, and the pooled SSE."""
    num = den = 0.0
    per = np.empty(len(segments))
    parts = []
    for i, s in enumerate(segments):
        lag = lag_s(s.t_s, tau)
        g = s.t_s - lag
        y = s.angle_rad - s.rate0_rps * lag
        gg = float(g @ g)
        per[i] = float(y @ g) / gg if gg > 0.0 else 0.0
        num += float(y @ g)
        den += gg
        parts.append((g, y))
    r_c = num / den if den > 0.0 else 0.0
    sse = sum(float(np.sum((y - r_c * g) ** 2)) for g, y in parts)
    return r_c, per, sse


def fit_yaw(
    segments: Sequence[Segment], tau_s: float | None = None
) -> tuple[float, float, FloatArray, float]:
    """``(r_c, τ_ψ, per-segment r_c, RMS error)`` of the first-order yaw model.

    With ``tau_s`` given only the rates are fitted.
    """
    if tau_s is None:
        lo, hi = (math.log(b) for b in TAU_BOUNDS_S)
        res = minimize_scalar(
            lambda lt: _yaw_rates(segments, math.exp(lt))[2],
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-5},
        )
        tau_s = math.exp(float(res.x))
    r_c, per, sse = _yaw_rates(segments, tau_s)
    n = sum(len(s.t_s) for s in segments)
    return r_c, tau_s, per, math.sqrt(sse / max(n, 1))


def pitch_curve(t_s: FloatArray, theta_c: float, tau_s: float, cap_rps: float) -> FloatArray:
    """The model's pitch ``θ(t)`` from 0 towards ``θ_c``, rate-capped (as ``at_speed``)."""
    theta = np.zeros_like(t_s)
    for k in range(len(t_s) - 1):
        dt = float(t_s[k + 1] - t_s[k])
        d = (theta_c - theta[k]) * -math.expm1(-dt / tau_s)
        theta[k + 1] = theta[k] + min(max(d, -cap_rps * dt), cap_rps * dt)
    return theta


def pitch_command(segments: Sequence[Segment], tau_s: float, cap_rps: float) -> float:
    """Least-squares ``θ_c`` of the segments for a given ``τ_θ``."""

    def sse(th: float) -> float:
        return sum(
            float(np.sum((pitch_curve(s.t_s, th, tau_s, cap_rps) - s.angle_rad) ** 2))
            for s in segments
        )

    res = minimize_scalar(
        sse, bounds=(-MAX_PITCH_RAD, MAX_PITCH_RAD), method="bounded", options={"xatol": 1e-7}
    )
    return float(res.x)


def fit_pitch(
    segments: Sequence[Segment], cap_rps: float, tau_s: float | None = None
) -> tuple[float, float, FloatArray, float]:
    """``(θ_c, τ_θ, per-segment θ_c, RMS error)`` of the rate-capped first-order pitch model.

    With ``tau_s`` given only the commands are fitted.
    """
    if tau_s is None:
        target = np.concatenate([s.angle_rad for s in segments])
        tail = np.concatenate([s.angle_rad[len(s.angle_rad) // 2 :] for s in segments])
        x0 = (min(max(float(np.mean(tail)), 1e-3), MAX_PITCH_RAD - 1e-3), 0.0)

        def resid(x: FloatArray) -> FloatArray:
            th, tau = float(x[0]), math.exp(float(x[1]))
            model = np.concatenate([pitch_curve(s.t_s, th, tau, cap_rps) for s in segments])
            out: FloatArray = model - target
            return out

        lo, hi = (math.log(b) for b in TAU_BOUNDS_S)
        res = least_squares(resid, x0, bounds=([0.0, lo], [MAX_PITCH_RAD, hi]), x_scale=[0.1, 1.0])
        theta_c, tau_s = float(res.x[0]), math.exp(float(res.x[1]))
    else:
        theta_c = pitch_command(segments, tau_s, cap_rps)
    per = np.array([pitch_command([s], tau_s, cap_rps) for s in segments])
    err = np.concatenate(
        [pitch_curve(s.t_s, theta_c, tau_s, cap_rps) - s.angle_rad for s in segments]
    )
    return theta_c, tau_s, per, float(np.sqrt(np.mean(err**2)))


def peak_rate_rps(segments: Sequence[Segment]) -> float:
    """Largest rate of change of the segments' angles between samples (rad/s)."""
    rates = [np.abs(np.diff(s.angle_rad) / np.diff(s.t_s)) for s in segments if len(s.t_s) > 1]
    return float(max((float(r.max()) for r in rates), default=0.0))
