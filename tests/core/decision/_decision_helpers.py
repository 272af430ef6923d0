"""Shared builders for the decision tests: paper grids, small random grids, maps."""

from __future__ import annotations

import functools
import math

import numpy as np

from fewbeam.decision import DecisionConfig, DecisionMaker
from fewbeam.map import PolarGrid
from fewbeam.sonar import SonarGeometry

PRIOR = 1e-6


def small_grids(
    seed: int, *, n_r: int = 14, max_range_m: float = 7.0
) -> tuple[tuple[PolarGrid], tuple[PolarGrid, PolarGrid]]:
    """A random small 3-D grid and its 2 x 2-D pair (centre sector straddling zero)."""
    rng = np.random.default_rng(seed)

    def edges(n_side: int) -> np.ndarray:
        half = math.radians(rng.uniform(3.0, 8.0))
        widths = np.radians(rng.uniform(10.0, 25.0, size=n_side))
        hi = half + np.cumsum(widths)
        return np.concatenate((-hi[::-1], [-half, half], hi))

    az, el = edges(int(rng.integers(1, 3))), edges(int(rng.integers(1, 3)))
    r = np.linspace(0.0, max_range_m, n_r + 1)
    n_az, n_el = len(az) - 1, len(el) - 1
    g3 = PolarGrid(r, az, el, np.zeros((n_az, n_el), dtype=np.int64), "3d")
    j0, k0 = n_az // 2, n_el // 2
    h = PolarGrid(r, az, el[k0 : k0 + 2], np.zeros((n_az, 1), dtype=np.int64), "horizontal")
    v = PolarGrid(r, az[j0 : j0 + 2], el, np.zeros((1, n_el), dtype=np.int64), "vertical")
    return (g3,), (h, v)


@functools.cache
def paper_3d() -> tuple[PolarGrid]:
    return (PolarGrid.from_geometry(SonarGeometry.paper_9beam()),)


@functools.cache
def paper_2x2() -> tuple[PolarGrid, PolarGrid]:
    return PolarGrid.pair_from_geometry(SonarGeometry.paper_9beam())


#: The paper's takeover rule: memoryless, released at the tolerance, a⁰ = hold heading.
PAPER_RULE: dict[str, object] = {
    "hold_min_decisions": 0,
    "release_factor": 1.0,
    "commit_side": False,
    "a0": "hold_heading",
    "horizon_min_m": 0.0,
    "saturation_probability": 1.0,
}


@functools.cache
def paper_maker(kind: str, **overrides: object) -> DecisionMaker:
    """A DecisionMaker on the paper grids with the paper's rule (cached: operators are
    built once per speed; the rule keeps no state from one choice to the next)."""
    grids = paper_3d() if kind == "3d" else paper_2x2()
    cfg = DecisionConfig(**{**PAPER_RULE, **overrides})  # type: ignore[arg-type]
    return DecisionMaker(grids, cfg, np.random.default_rng(0))


def empty_maps(grids: tuple[PolarGrid, ...], prior: float = PRIOR) -> list[np.ndarray]:
    return [np.full(g.shape, prior) for g in grids]
