"""Slow, obviously correct references that the benchmark checks the fast code against.

Private to :mod:`fewbeam.bench`. Each function is the simplest correct implementation of
one step of the pipeline, written from its definition (``docs/theory.md``), with loops
where the fast code vectorises and with fresh operators where it caches:

- :func:`propagate_oracle`: every velocity sample's exact translation operator, built
  afresh (no lattice, no collapse, no cache), then every rotation sample's exact sector
  overlaps, combined by the paper's clamped sum;
- :func:`llr_oracle`: the exponential-intensity log-likelihood ratio, cell by cell;
- :func:`bayes_update_oracle`: the clamped log-odds update, cell by cell;
- :func:`collision_oracle`: ``P(x) = 1 - Π (1 - w_i p_i)`` over each trajectory's swept
  cells, by a loop over the rows of the 0/1 swept-cell operator.

They are also the "simplest correct implementation" against which the benchmark states
the speed-up of the fast code.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from fewbeam.decision import DecisionMaker
from fewbeam.map import PolarGrid
from fewbeam.measurement import MeasurementModel
from fewbeam.motion import MotionDistribution, sector_overlap, translation_operator

__all__ = ["bayes_update_oracle", "collision_oracle", "llr_oracle", "propagate_oracle"]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


def propagate_oracle(
    grid: PolarGrid,
    probability: FloatArray,
    distribution: MotionDistribution,
    tau_s: float,
    prior: float,
    quadrature_points: tuple[int, int] = (4, 4),
) -> FloatArray:
    """The sum-rule propagation with exact per-sample operators (translation, then rotation).

    ``p' = clip(prior + Σ_s w_s W(v_s τ) (p - prior))`` for the translation samples ``s``,
    then the same with the Kronecker product of the yaw and pitch sector overlaps for
    each rotation sample (yaw only on a horizontal grid, pitch only on a vertical one).
    """
    x = probability.reshape(-1) - prior
    y = np.zeros_like(x)
    for v, w in zip(distribution.translation_mps, distribution.translation_weights, strict=True):
        d = np.asarray(v, dtype=np.float64) * tau_s
        y += w * (translation_operator(grid, d, quadrature_points).matrix @ x)
    p = np.clip(prior + y, 0.0, 1.0).reshape(grid.shape)
    use_yaw = grid.kind in ("3d", "horizontal")
    use_pitch = grid.kind in ("3d", "vertical")
    n_az, n_el, n_r = grid.shape
    x2 = (p - prior).reshape(n_az * n_el, n_r)
    out = np.zeros_like(x2)
    for (r, q), w in zip(distribution.rotation_rps, distribution.rotation_weights, strict=True):
        yaw = float(r) * tau_s if use_yaw else 0.0
        pitch = float(q) * tau_s if use_pitch else 0.0
        a = sector_overlap(grid.azimuth_edges_rad, yaw, "angle")
        e = sector_overlap(grid.elevation_edges_rad, pitch, "sine")
        out += w * (np.kron(a, e) @ x2)
    result: FloatArray = np.clip(prior + out, 0.0, 1.0).reshape(grid.shape)
    return result


def llr_oracle(
    level_db: FloatArray, background_db: FloatArray, model: MeasurementModel
) -> tuple[FloatArray, BoolArray]:
    """Exponential-intensity LLR per cell, ``ln(1/k) + (I/m0)(1 - 1/k)``, and where it applies.

    ``k = 10^(Δ/10)``, ``I = 10^(z/10)``, ``m0 = 10^(μ0/10)``; clipped to the model's cap.
    Only samples that are finite, within the level limits and below saturation are
    compared (the others take the model's documented special cases).
    """
    k = 10.0 ** (model.sensitivity_db / 10.0)
    llr = np.zeros_like(level_db)
    used = np.zeros(level_db.shape, dtype=bool)
    for b in range(level_db.shape[0]):
        for i in range(level_db.shape[1]):
            z, mu0 = float(level_db[b, i]), float(background_db[b, i])
            if not (math.isfinite(z) and math.isfinite(mu0)):
                continue
            if not model.min_level_db <= z <= model.max_level_db:
                continue
            if model.saturation_db is not None and z >= model.saturation_db:
                continue
            ratio = 10.0 ** ((z - mu0) / 10.0)
            value = -math.log(k) + ratio * (1.0 - 1.0 / k)
            llr[b, i] = min(model.max_abs_llr, max(-model.max_abs_llr, value))
            used[b, i] = True
    return llr, used


def bayes_update_oracle(
    grid: PolarGrid,
    log_odds: FloatArray,
    llr: FloatArray,
    valid: BoolArray,
    bounds: tuple[float, float],
) -> FloatArray:
    """``l' = clip(l + LLR(beam, bin))`` for every observed cell, by loops."""
    lmin, lmax = bounds
    out = log_odds.copy()
    for j in range(grid.n_az):
        for k in range(grid.n_el):
            b = int(grid.sector_beam[j, k])
            if b < 0:
                continue
            for i in range(grid.n_r):
                if valid[b, i] and not math.isnan(llr[b, i]):
                    out[j, k, i] = min(lmax, max(lmin, out[j, k, i] + llr[b, i]))
    return out


def collision_oracle(
    maker: DecisionMaker, probabilities: list[FloatArray], speed_mps: float
) -> FloatArray:
    """``P(x)`` per action (mean over its trajectories) by a loop over swept cells.

    The 0/1 swept-cell operator is the maker's own; the near-cell weights
    ``w_i = (I_x - i c_d) / I_x`` are re-derived from their definition.
    """
    op = maker.swept_operator(speed_mps)
    c_d = maker.config.c_d
    flat = []
    weights = []
    for g, p in zip(maker.grids, probabilities, strict=True):
        flat.append(np.asarray(p, dtype=np.float64).reshape(-1))
        i = np.arange(g.n_cells) % g.n_r
        weights.append((g.n_r - i * c_d) / g.n_r)
    p_all = np.concatenate(flat)
    w_all = np.concatenate(weights)
    n_rows = op.shape[0]
    p_traj = np.empty(n_rows)
    for t in range(n_rows):
        survive = 1.0
        for c in op.indices[op.indptr[t] : op.indptr[t + 1]]:
            survive *= 1.0 - min(w_all[c] * p_all[c], 1.0 - 2.0**-52)
        p_traj[t] = 1.0 - survive
    out: FloatArray = np.clip(p_traj.reshape(len(maker.actions), -1).mean(axis=1), 0.0, 1.0)
    return out
