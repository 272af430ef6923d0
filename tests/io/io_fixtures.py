"""Small run logs for the I/O tests (20 pings x 9 beams x 219 bins).

A uniquely named module (not ``conftest``) so that ``from io_fixtures import make_log``
cannot pick up another directory's conftest when the whole suite runs.
"""

from __future__ import annotations

import json

import numpy as np

from fewbeam import SonarGeometry
from fewbeam.io import (
    Avoidance,
    Environment,
    Navigation,
    Provenance,
    RawCounts,
    RunLog,
    Truth,
)

N_PINGS = 20
ACTIONS = ("straight", "left", "right", "up", "down")


def make_log(*, seed: int = 1, counts: bool = False, optional: bool = True) -> RunLog:
    """A run with every part filled; levels are float32-representable (quarter dB steps)."""
    rng = np.random.default_rng(seed)
    g = SonarGeometry.paper_9beam()
    t = np.arange(1, N_PINGS + 1) / 10  # k/10 s: exact through nanosecond stamps
    level = rng.integers(200, 600, size=(N_PINGS, g.n_beams, g.n_bins)) / 4.0
    level[3, 2, 10:20] = np.nan
    n_nav = 2 * N_PINGS + 1
    t_nav = np.arange(n_nav) / 20
    nav = Navigation(
        t_nav,
        north_m=rng.normal(0, 10, n_nav),
        east_m=rng.normal(0, 10, n_nav),
        depth_m=rng.uniform(1, 10, n_nav),
        roll_rad=rng.normal(0, 0.05, n_nav),
        pitch_rad=rng.normal(0, 0.1, n_nav),
        heading_rad=rng.uniform(-3, 3, n_nav),
        speed_mps=rng.uniform(1, 2, n_nav),
        sway_mps=rng.normal(0, 0.1, n_nav),
        heave_mps=rng.normal(0, 0.1, n_nav),
        yaw_rate_rps=rng.normal(0, 0.1, n_nav),
        pitch_rate_rps=rng.normal(0, 0.1, n_nav),
        altitude_m=np.where(np.arange(n_nav) % 7 == 0, np.nan, rng.uniform(2, 5, n_nav)),
    )
    p = rng.uniform(0, 1, (N_PINGS, len(ACTIONS)))
    loss = rng.uniform(0, 10, (N_PINGS, len(ACTIONS)))
    best = tuple(ACTIONS[int(i)] for i in np.argmin(loss, axis=1))
    takeover = rng.uniform(size=N_PINGS) < 0.3
    action = tuple(b if tk else "straight" for b, tk in zip(best, takeover, strict=True))
    action = ("", *action[1:])
    avoidance = Avoidance(
        ACTIONS,
        action,
        takeover,
        best,
        p,
        loss,
        rng.integers(0, 8, N_PINGS).astype(np.uint32),
        ("no_navigation", "map_saturated", "late_ping"),
        json.dumps({"sensitivity_db": 7.0, "risk_tolerance": 0.01}),
    )
    truth = Truth(
        ("buoy", "pier"),
        ("sphere", "box"),
        rng.normal(0, 20, (N_PINGS, 2, 3)),
        rng.uniform(1, 30, N_PINGS),
        rng.uniform(1, 30, (N_PINGS, 2)),
    )
    raw = None
    if counts:
        raw = RawCounts(
            rng.integers(0, 2**16, size=(N_PINGS, g.n_beams, g.n_bins), dtype=np.uint16),
            0.01,
            40.0,
            20.0,
            0.003,
        )
    return RunLog(
        g,
        t,
        nav,
        Provenance(
            "0.1.0",
            "claytor",
            "2025-06-01T12:00:00+00:00",
            json.dumps({"scenario": "claytor", "seed": 7}),
            seed=7,
            notes=("made by the test fixture",),
        ),
        level_db=level,
        counts=raw,
        environment=Environment(1481.5, 10.25, 18.0, 0.0, 400e3) if optional else None,
        avoidance=avoidance if optional else None,
        truth=truth if optional else None,
    )
