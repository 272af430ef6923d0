"""A seeded synthetic run log for the replay tests: a straight leg toward a target, with
Rayleigh-faded background, a target echo closing in along the centre beam and bursts of
broadband "boat noise" in the port beams while no target is in the corridor."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from fewbeam.io import Avoidance, Navigation, Provenance, RunLog, Truth
from fewbeam.measurement import draw_levels
from fewbeam.sonar import SonarGeometry

FloatArray = npt.NDArray[np.float64]

SPEED_MPS = 1.5
DEPTH_M = 10.0
#: The target: 60 m north of the start, 1 m to starboard of the track (passed at 40 s).
TARGET_NED_M = (60.0, 1.0, DEPTH_M)
#: Boats passing after the target: each one's noise raises the far background of the port
#: beams from 0 up to a peak and back, linearly: (start s, end s, peak dB).
NOISE_PASSES = ((42.0, 47.0, 3.0), (48.0, 53.0, 4.5), (54.0, 59.0, 6.0))
NOISE_BEAMS = ("H-2", "H-1")
DURATION_S = 61.0


def background_db(geometry: SonarGeometry) -> FloatArray:
    """Mean background level per bin (dB): reverberation decaying to a 60 dB noise floor."""
    r = geometry.bin_centres_m
    return np.asarray(60.0 + 15.0 * np.exp(-r / 4.0))


def echo_excess_db(range_m: float) -> float:
    """Mean echo level above the far background (dB) at a target range: 20 log10 spreading."""
    return 8.0 - 20.0 * math.log10(max(range_m, 1.0) / 10.0)


def synthetic_log(
    seed: int = 11,
    *,
    duration_s: float = DURATION_S,
    target: bool = True,
    noise: bool = True,
    decisions: bool = True,
) -> RunLog:
    """The run (``docs`` of this module); the same seed gives the same log."""
    rng = np.random.default_rng(seed)
    g = SonarGeometry.paper_9beam()
    n = round(duration_s / g.ping_interval_s)
    t = np.arange(n) * g.ping_interval_s
    north = SPEED_MPS * t
    bg = background_db(g)
    mean_int = np.broadcast_to(10.0 ** (bg / 10.0), (n, g.n_beams, g.n_bins)).copy()
    floor = 10.0 ** (60.0 / 10.0)
    if noise:
        rows = [g.beam_index(b) for b in NOISE_BEAMS]
        for start, end, peak_db in NOISE_PASSES:
            mid, half = 0.5 * (start + end), 0.5 * (end - start)
            raise_db = peak_db * np.clip(1.0 - np.abs(t - mid) / half, 0.0, None)
            extra = floor * (10.0 ** (raise_db / 10.0) - 1.0)
            mean_int[:, rows, :] += extra[:, None, None]
    tgt = np.asarray(TARGET_NED_M)
    rel = tgt[None, :] - np.stack([north, np.zeros(n), np.full(n, DEPTH_M)], axis=1)
    rng_m = np.linalg.norm(rel, axis=1)
    az = np.arctan2(rel[:, 1], rel[:, 0])
    if target:
        h_rows = g.horizontal_fan_indices
        edges = g.azimuth_edges_rad
        for i in range(n):
            if rel[i, 0] <= 0 or rng_m[i] > g.max_range_m:
                continue
            j = int(np.searchsorted(edges, az[i]) - 1)
            if not 0 <= j < len(h_rows):
                continue
            row = h_rows[j]
            k = int(np.searchsorted(g.range_edges_m, rng_m[i]) - 1)
            excess = floor * 10.0 ** (echo_excess_db(float(rng_m[i])) / 10.0)
            mean_int[i, row, max(k, 0) : min(k + 2, g.n_bins)] += excess
    # float32-representable levels, so that a ROS 2 bag (float32 images) holds them exactly.
    level = draw_levels(10.0 * np.log10(mean_int), rng).astype(np.float32).astype(np.float64)
    nav = Navigation(
        t_s=t,
        north_m=north,
        east_m=np.zeros(n),
        depth_m=np.full(n, DEPTH_M),
        roll_rad=np.zeros(n),
        pitch_rad=np.zeros(n),
        heading_rad=np.zeros(n),
        speed_mps=np.full(n, SPEED_MPS),
        sway_mps=np.zeros(n),
        heave_mps=np.zeros(n),
        yaw_rate_rps=np.zeros(n),
        pitch_rate_rps=np.zeros(n),
        altitude_m=np.full(n, 17.0),
    )
    clearance = rng_m - 0.15 - 0.1
    truth = Truth(
        ("buoy",), ("sphere",), np.broadcast_to(tgt, (n, 1, 3)), clearance, clearance[:, None]
    )
    avoidance = None
    if decisions:
        names = ("straight", "left", "right", "up", "down")
        avoidance = Avoidance(
            names,
            ("straight",) * n,
            np.zeros(n, dtype=np.bool_),
            ("straight",) * n,
            np.zeros((n, 5)),
            np.zeros((n, 5)),
            np.zeros(n, dtype=np.uint32),
            (),
            '{"measurement": {"sensitivity_db": 7.0}}',
        )
    provenance = Provenance(
        "test", "synthetic replay log", "2025-01-01T00:00:00+00:00", seed=seed,
        configuration_json='{"metrics": {"corridor_half_width_m": 10.0}}',
    )  # fmt: skip
    return RunLog(g, t, nav, provenance, level_db=level, avoidance=avoidance, truth=truth)
