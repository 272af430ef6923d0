"""Rotation overlaps against a slow loop, and the sector-shift properties."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam import SonarGeometry
from fewbeam.map import PolarGrid
from fewbeam.motion import MotionConfig, MotionDistribution, Propagator, sector_overlap

PRIOR = 1e-6


def _loop_overlap(edges: list[float], shift: float, sine: bool) -> np.ndarray:
    """Obvious per-pair interval overlap: destination [b0, b1], source shifted by -shift."""
    n = len(edges) - 1
    f = math.sin if sine else (lambda x: x)
    out = np.zeros((n, n))
    for i in range(n):
        b0, b1 = edges[i], edges[i + 1]
        for m in range(n):
            a0, a1 = edges[m] - shift, edges[m + 1] - shift
            lo, hi = max(a0, b0), min(a1, b1)
            if hi > lo:
                out[i, m] = (f(hi) - f(lo)) / (f(b1) - f(b0))
    return out


@settings(max_examples=60, deadline=None)
@given(
    widths=st.lists(st.floats(0.02, 0.5), min_size=1, max_size=7),
    start=st.floats(-0.5, 0.0),
    shift=st.floats(-1.0, 1.0),
    sine=st.booleans(),
)
def test_sector_overlap_matches_the_loop(
    widths: list[float], start: float, shift: float, sine: bool
) -> None:
    edges = [start]
    for w in widths:
        edges.append(edges[-1] + w)
    if edges[-1] >= 1.5:
        return
    fast = sector_overlap(np.array(edges), shift, "sine" if sine else "angle")
    np.testing.assert_allclose(fast, _loop_overlap(edges, shift, sine), atol=1e-12)
    assert np.all(fast.sum(axis=1) <= 1 + 1e-12)


@settings(max_examples=20, deadline=None)
@given(
    n_beams=st.integers(3, 16), steps=st.integers(-2, 2), combine=st.sampled_from(["sum", "union"])
)
def test_yaw_by_whole_sectors_moves_each_sector_onto_its_neighbour(
    n_beams: int, steps: int, combine: str
) -> None:
    geometry = SonarGeometry.uniform_fan(n_beams, span_deg=60.0, n_bins=7)
    grid = PolarGrid.from_geometry(geometry)
    width = math.radians(60.0) / n_beams
    prop = Propagator(grid, MotionConfig(combine=combine))  # type: ignore[arg-type]
    rng = np.random.default_rng(n_beams)
    p = rng.uniform(0, 0.9, grid.shape)
    tau = 0.1
    rate = steps * width / tau
    dist = MotionDistribution.normal([0, 0, 0, rate, 0], [0] * 5)
    out = prop.propagate(p, dist, tau, PRIOR)
    # yaw to starboard by k sectors: sector j now holds what sector j + k held
    for j in range(grid.n_az):
        src = j + steps
        expected = p[src] if 0 <= src < grid.n_az else np.full_like(p[0], PRIOR)
        np.testing.assert_allclose(out[j], expected, atol=1e-9)


def test_pitch_moves_the_vertical_fan_and_rotating_in_takes_the_prior() -> None:
    geometry = SonarGeometry.paper_9beam()
    _, vertical = PolarGrid.pair_from_geometry(geometry)
    prop = Propagator(vertical)
    p = np.full(vertical.shape, 0.5)
    # nose up by 10 deg: the top 10 deg of V+2 (35..45 deg) has no source above the fan
    dist = MotionDistribution.normal([0, 0, 0, 0, math.radians(100.0)], [0] * 5)
    out = prop.propagate(p, dist, 0.1, PRIOR)
    top = vertical.elevation_edges_rad[-2:]
    lo = top[1] - math.radians(10.0)
    expected = PRIOR + (0.5 - PRIOR) * (math.sin(lo) - math.sin(top[0])) / (
        math.sin(top[1]) - math.sin(top[0])
    )
    np.testing.assert_allclose(out[0, -1], expected, rtol=1e-12)
    np.testing.assert_allclose(out[0, :-1], 0.5, rtol=1e-12)


def test_planar_grids_take_only_their_in_plane_rotation() -> None:
    h, v = PolarGrid.pair_from_geometry(SonarGeometry.paper_9beam())
    yaw_only = MotionDistribution.normal([0, 0, 0, 0.5, 0], [0] * 5)
    pitch_only = MotionDistribution.normal([0, 0, 0, 0, 0.5], [0] * 5)
    rng = np.random.default_rng(3)
    ph, pv = rng.uniform(size=h.shape), rng.uniform(size=v.shape)
    assert np.array_equal(Propagator(h).propagate(ph, pitch_only, 0.1, PRIOR), ph)
    assert np.array_equal(Propagator(v).propagate(pv, yaw_only, 0.1, PRIOR), pv)
    assert not np.allclose(Propagator(h).propagate(ph, yaw_only, 0.1, PRIOR), ph)
    assert not np.allclose(Propagator(v).propagate(pv, pitch_only, 0.1, PRIOR), pv)
