"""The sparse collision probabilities against a slow loop over trajectories and cells."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from _decision_helpers import small_grids
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam.decision import DecisionConfig, DecisionMaker, swept_cell_operator
from fewbeam.map import PolarGrid

_PLANE = {"horizontal": ("straight", "left", "right"), "vertical": ("straight", "up", "down")}


def _cells(a: object, t: int) -> list[int]:
    indptr, indices = a.indptr, a.indices  # type: ignore[attr-defined]
    return [int(c) for c in indices[indptr[t] : indptr[t + 1]]]


def _oracle(
    dm: DecisionMaker, probs: list[npt.NDArray[np.float64]], speed: float
) -> npt.NDArray[np.float64]:
    """P_k = mean over trajectories of 1 - prod over swept cells of (1 - w_i p), by loops.

    Swept cells are taken per grid from ``swept_cell_operator`` (checked against a dense
    sampler elsewhere); which action is scored on which grid, the centre-sector rule, the
    blanking range and the weights are re-derived here from their definitions.
    """
    cfg = dm.config
    step_m = min(0.5 * _bin(dm.grids[0]), 0.5 * cfg.tube_radius_m)
    u = round(speed / cfg.speed_step_mps) * cfg.speed_step_mps
    ts = dm.ensemble.at_speed(
        u, horizon_s=cfg.horizon_at(u, float(dm.grids[0].range_edges_m[-1])), step_m=step_m
    )
    n_r = dm.grids[0].n_r
    out = np.zeros(len(cfg.actions))
    for k, action in enumerate(cfg.actions):
        total = 0.0
        for n in range(cfg.n_trajectories):
            path = ts.points_m[k, n][None]
            survive = 1.0
            for g, p in zip(dm.grids, probs, strict=True):
                if g.kind != "3d" and action not in _PLANE[g.kind]:
                    continue
                swept = _cells(swept_cell_operator(g, path, cfg.tube_radius_m), 0)
                for c in swept:
                    j, rest = divmod(c, g.n_el * g.n_r)
                    kk, i = divmod(rest, g.n_r)
                    if g.kind == "vertical" and action == "straight" and _is_centre(dm, kk):
                        continue  # counted on the horizontal map
                    if g.range_edges_m[i + 1] <= cfg.blanking_m:
                        continue  # inside the blanking range: never swept
                    w = (n_r - i * cfg.c_d) / n_r
                    survive *= 1.0 - w * p[j, kk, i]
            total += 1.0 - survive
        out[k] = total / cfg.n_trajectories
    return out


def _bin(g: PolarGrid) -> float:
    return float(np.diff(g.range_edges_m).min())


def _is_centre(dm: DecisionMaker, k: int) -> bool:
    h, v = dm.grids
    return bool(
        np.isclose(v.elevation_edges_rad[k], h.elevation_edges_rad[0])
        and np.isclose(v.elevation_edges_rad[k + 1], h.elevation_edges_rad[1])
    )


@settings(max_examples=8, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    pair=st.booleans(),
    speed=st.floats(0.0, 0.5),
    c_d=st.floats(0.0, 1.0),
    log_p=st.floats(-6.0, -0.5),
)
def test_sparse_matches_loop_oracle(
    seed: int, pair: bool, speed: float, c_d: float, log_p: float
) -> None:
    g3, g2 = small_grids(seed)
    grids: tuple[PolarGrid, ...] = g2 if pair else g3
    cfg = DecisionConfig(
        n_trajectories=3,
        horizon_s=8.0,
        max_speed_mps=0.5,
        c_d=c_d,
        vehicle_radius_m=0.1,
        margin_m=0.15,
    )
    dm = DecisionMaker(grids, cfg, np.random.default_rng(seed))
    rng = np.random.default_rng(seed + 1)
    probs = [np.clip(10.0 ** rng.uniform(log_p - 2, log_p, g.shape), 0, 1) for g in grids]
    res = dm.choose(tuple(probs), speed)
    expected = _oracle(dm, probs, speed)
    got = np.array([res.collision_probability[a] for a in cfg.actions])
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-15)


def test_oracle_detects_the_centre_sector_rule() -> None:
    """Counting the vertical centre sector for straight would change P_straight."""
    _, grids = small_grids(5)
    cfg = DecisionConfig(n_trajectories=2, horizon_s=8.0, max_speed_mps=0.5)
    dm = DecisionMaker(grids, cfg, np.random.default_rng(0))
    probs = [np.full(g.shape, 0.01) for g in grids]
    res = dm.choose(tuple(probs), 0.4)
    np.testing.assert_allclose(res.collision_probability["straight"], _oracle(dm, probs, 0.4)[0])
    bumped = [probs[0], probs[1].copy()]
    k0 = [k for k in range(grids[1].n_el) if _is_centre(dm, k)]
    assert len(k0) == 1
    bumped[1][:, k0[0], :] = 0.5  # the vertical copy of the centre beam
    res2 = dm.choose(tuple(bumped), 0.4)
    assert res2.collision_probability["straight"] == res.collision_probability["straight"]
    assert res2.collision_probability["up"] > res.collision_probability["up"]
