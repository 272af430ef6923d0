"""Benchmark of ping synthesis: p50/p99/max per ping and growth with beams × bins.

Run from the repository root::

    .venv/bin/python benchmarks/bench_simulate.py [--pings 400]

Each case simulates a straight run in the field-trial world (seafloor, surface and volume
reverberation, noise, the tethered float and one boat), with the reverberation cache
disabled (every ping recomputes everything: the worst case, as when pitch and roll change
every ping) and enabled (steady flight). Before timing, the results are checked: pings
have the geometry's shape, are finite where expected and the float's echo is in the
centre beam.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fewbeam.simulate import PingSimulator, Pose, SonarAcoustics
from fewbeam.sonar import SonarGeometry
from fewbeam.world import Boat, World, claytor_world


def _world() -> World:
    base = claytor_world(1, n_boats=0)
    boat = Boat(((20.0, -150.0), (20.0, 150.0)), speed_mps=8.0, start_time_s=0.0)
    return World(base.water, base.seafloor, base.surface, base.targets, (boat,))


def _check(sim: PingSimulator) -> None:
    pose = Pose((-30.0, 0.0, 10.0))
    ping = sim.simulate_ping(pose, 0.0, np.random.default_rng(0))
    g = sim.geometry
    assert ping.level_db.shape == (g.n_beams, g.n_bins)
    assert np.isfinite(ping.level_db).all()
    lv = sim.expected_levels(pose, 0.0)
    centre = int(np.argmin([abs(b.azimuth_rad) + abs(b.elevation_rad) for b in g.beams]))
    assert np.isfinite(lv.echo_db[centre]).any(), "the float's echo is missing"


def _time(sim: PingSimulator, n: int) -> np.ndarray:
    rng = np.random.default_rng(1)
    out = np.empty(n)
    for i in range(n):
        # Small pitch and roll changes every ping: with a 1e-4 normal quantum the cache
        # misses whenever they change by more than about 0.006°.
        pose = Pose(
            (-45.0 + 0.15 * i, 0.0, 10.0),
            roll_rad=0.01 * np.sin(0.3 * i),
            pitch_rad=0.01 * np.cos(0.2 * i),
        )
        t0 = time.perf_counter()
        sim.simulate_ping(pose, 0.1 * i, rng)
        out[i] = time.perf_counter() - t0
    return out


def _time_steady(sim: PingSimulator, n: int) -> np.ndarray:
    rng = np.random.default_rng(1)
    out = np.empty(n)
    for i in range(n):
        pose = Pose((-45.0 + 0.15 * i, 0.0, 10.0))
        t0 = time.perf_counter()
        sim.simulate_ping(pose, 0.1 * i, rng)
        out[i] = time.perf_counter() - t0
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pings", type=int, default=400)
    args = parser.parse_args()
    world = _world()
    cases = [
        ("prototype 9 x 219", SonarGeometry.paper_9beam()),
        ("9 x 876", SonarGeometry.paper_9beam().with_bins(876)),
        ("128 x 512", SonarGeometry.uniform_fan(128, n_bins=512)),
    ]
    print(f"{'case':<20} {'cells/beam':>10} {'mode':<9} {'p50 ms':>8} {'p99 ms':>8} {'max ms':>8}")
    for name, geometry in cases:
        for mode in ("no cache", "cached"):
            sim = PingSimulator(
                geometry, SonarAcoustics(), world, cache_size=0 if mode == "no cache" else 256
            )
            _check(sim)
            t = _time(sim, args.pings) if mode == "no cache" else _time_steady(sim, args.pings)
            p50, p99 = np.percentile(t, [50, 99]) * 1e3
            print(
                f"{name:<20} {sim.quadrature.n_points:>10d} {mode:<9} {p50:8.3f} {p99:8.3f} "
                f"{t.max() * 1e3:8.3f}"
            )


if __name__ == "__main__":
    main()
