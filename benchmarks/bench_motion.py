"""Cost of one map propagation with a new velocity every ping (not a test).

Run: ``.venv/bin/python benchmarks/bench_motion.py``. Prints p50 / p99 / max per case
after a warm-up that fills the translation cache for the speeds the run visits, and the
quantisation error of the translation cache against unquantised operators.
"""

from __future__ import annotations

import time

import numpy as np

from fewbeam import NavState, SonarGeometry
from fewbeam.map import PolarGrid
from fewbeam.motion import (
    MotionConfig,
    Propagator,
    motion_distribution_from_nav,
    translation_operator,
)

PRIOR = 1e-6
TAU = 0.1


def navs(n: int, rng: np.random.Generator) -> list[NavState]:
    """A slowly wandering nav solution: new values every ping (DVL + gyro spreads)."""
    speed = 1.5 + np.cumsum(rng.normal(0, 0.005, n))
    sway = np.cumsum(rng.normal(0, 0.002, n))
    yaw = np.cumsum(rng.normal(0, 0.002, n))
    return [
        NavState(
            t_s=i * TAU,
            speed_mps=float(speed[i]),
            speed_std_mps=0.03,
            sway_mps=float(sway[i]),
            sway_std_mps=0.01,
            heave_mps=0.0,
            heave_std_mps=0.01,
            yaw_rate_rps=float(yaw[i]),
            yaw_rate_std_rps=0.005,
            pitch_rate_rps=0.0,
            pitch_rate_std_rps=0.005,
        )
        for i in range(n)
    ]


def bench(grids: tuple[PolarGrid, ...], combine: str, n: int = 400) -> dict[str, float]:
    cfg = MotionConfig(combine=combine)  # type: ignore[arg-type]
    props = [Propagator(g, cfg) for g in grids]
    rng = np.random.default_rng(1)
    maps = [rng.uniform(0, 0.01, g.shape) for g in grids]
    sequence = navs(n, rng)
    dists = [motion_distribution_from_nav(nav, cfg) for nav in sequence]
    for d in dists:  # warm-up: build every operator the run needs
        for p in props:
            p.warm(d, TAU)
    times = []
    for d in dists:
        t0 = time.perf_counter()
        for k, p in enumerate(props):
            maps[k] = p.propagate(maps[k], d, TAU, PRIOR)
        times.append(time.perf_counter() - t0)
    t = np.array(times) * 1e6
    cold_t0 = time.perf_counter()
    Propagator(grids[0], cfg).translation_operator((30, 0, 0))
    cold = (time.perf_counter() - cold_t0) * 1e3
    return {
        "p50_us": float(np.percentile(t, 50)),
        "p99_us": float(np.percentile(t, 99)),
        "max_us": float(t.max()),
        "operators": float(sum(len(p._ops) for p in props)),
        "build_ms": cold,
    }


def quantisation_error(grid: PolarGrid, step: float) -> tuple[float, float]:
    """Max |W(d) p - W(d_q) p| over random d, for a unit step field and a random field."""
    rng = np.random.default_rng(2)
    worst_step, worst_rand = 0.0, 0.0
    prop = Propagator(grid, MotionConfig(displacement_step_m=step))
    for _ in range(5):
        d = np.array([rng.uniform(0.05, 0.25), rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02)])
        exact = translation_operator(grid, d, prop.config.quadrature_points).matrix
        quant = prop.translation_operator(prop.lattice_key(d)).matrix
        field = np.zeros(grid.shape)
        field[..., grid.n_r // 2 :] = 1.0
        rand = rng.uniform(0, 1, grid.n_cells)
        worst_step = max(worst_step, float(np.abs((exact - quant) @ field.reshape(-1)).max()))
        worst_rand = max(worst_rand, float(np.abs((exact - quant) @ rand).max()))
    return worst_step, worst_rand


def main() -> None:
    base = SonarGeometry.paper_9beam()
    print("propagate (translation + rotation), new nav velocity every ping, after warm-up")
    print(f"{'case':32s} {'p50 µs':>8s} {'p99 µs':>8s} {'max µs':>8s} {'ops':>5s} {'miss ms':>8s}")
    for n_bins in (219, 438, 876):
        g = base.with_bins(n_bins)
        for rep in ("2x2d", "3d"):
            grids = (
                PolarGrid.pair_from_geometry(g) if rep == "2x2d" else (PolarGrid.from_geometry(g),)
            )
            for combine in ("sum", "union"):
                r = bench(grids, combine, n=300 if n_bins == 219 else 150)
                name = f"{rep} {n_bins} bins {combine}"
                print(
                    f"{name:32s} {r['p50_us']:8.1f} {r['p99_us']:8.1f} {r['max_us']:8.1f} "
                    f"{int(r['operators']):5d} {r['build_ms']:8.1f}"
                )
    print("\ntranslation cache quantisation error (max abs change of a propagated probability)")
    grid = PolarGrid.from_geometry(base)
    for step in (0.0025, 0.005, 0.01):
        e_step, e_rand = quantisation_error(grid, step)
        print(f"step {step * 1e3:4.1f} mm: step field {e_step:.4f}, random field {e_rand:.4f}")


if __name__ == "__main__":
    main()
