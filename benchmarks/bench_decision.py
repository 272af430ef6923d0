"""Benchmark of ``DecisionMaker.choose`` on the paper's 9-beam grids (2 x 2-D and 3-D).

Run: ``python benchmarks/bench_decision.py [--repeats N]``. Prints the one-off operator
build time and p50 / p99 / max of ``choose`` per map kind, after checking that the
decision is right on a map with an echo dead ahead (a benchmark checks before it times).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fewbeam.decision import DecisionConfig, DecisionMaker
from fewbeam.map import PolarGrid
from fewbeam.sonar import SonarGeometry


def _maps(grids: tuple[PolarGrid, ...], rng: np.random.Generator) -> list[tuple[np.ndarray, ...]]:
    """A few maps: background near the 1e-6 floor, some with an echo ahead."""
    out = []
    for k in range(16):
        ps = [np.clip(rng.lognormal(np.log(1e-6), 1.0, g.shape), 0.0, 1.0) for g in grids]
        if k % 2:
            c = grids[0].n_el // 2
            ps[0][grids[0].n_az // 2, c, 40 + k : 44 + k] = 0.9
        out.append(tuple(ps))
    return out


def bench(kind: str, repeats: int) -> dict[str, float]:
    geometry = SonarGeometry.paper_9beam()
    grids: tuple[PolarGrid, ...]
    if kind == "3d":
        grids = (PolarGrid.from_geometry(geometry),)
    else:
        grids = PolarGrid.pair_from_geometry(geometry)
    rng = np.random.default_rng(7)
    t0 = time.perf_counter()
    dm = DecisionMaker(grids, DecisionConfig(), np.random.default_rng(0))
    dm.swept_operator(1.5)
    build_s = time.perf_counter() - t0
    maps = _maps(grids, rng)
    # Check before timing: an echo ahead makes it take over, the background does not.
    assert dm.choose(maps[1], 1.5, (0.0, 0.0)).takeover
    assert not dm.choose(maps[0], 1.5, (0.0, 0.0)).takeover
    dm.reset()
    times = np.empty(repeats)
    for i in range(repeats):
        m = maps[i % len(maps)]
        t = time.perf_counter()
        dm.choose(m, 1.5, (0.05, 0.0))
        times[i] = time.perf_counter() - t
    return {
        "build_s": build_s,
        "p50_us": float(np.percentile(times, 50) * 1e6),
        "p99_us": float(np.percentile(times, 99) * 1e6),
        "max_us": float(times.max() * 1e6),
        "nnz": float(dm.swept_operator(1.5).nnz),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=5000)
    args = parser.parse_args()
    for kind in ("2x2d", "3d"):
        r = bench(kind, args.repeats)
        print(
            f"{kind:5s} choose p50 {r['p50_us']:7.1f} us  p99 {r['p99_us']:7.1f} us  "
            f"max {r['max_us']:8.1f} us  | operator build {r['build_s'] * 1e3:6.0f} ms, "
            f"nnz {int(r['nnz'])}"
        )


if __name__ == "__main__":
    main()
