"""``fewbeam bench``'s run: the modes, the cases in order, the goals, the report's JSON."""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fewbeam.bench._avoider import bench_avoider, check_scripted_approach
from fewbeam.bench._base import Progress, check, stats_us
from fewbeam.bench._machine import bench_imports, machine_info
from fewbeam.bench._report import BenchReport
from fewbeam.sonar import SonarGeometry

__all__ = ["run_benchmarks"]

#: Goals of issues 4 and 7 (this project's reference machine, one core): (name, key path,
#: bound, kind). Issue 4 asks the default (2 x 2-D) step for a p50 of 0.5 ms; issue 7 sets
#: the stricter targets.
GOALS: tuple[tuple[str, str, float, str], ...] = (
    ("2x2d step p50, issue 4 (us)", "avoider_step_us.2x2d.p50", 500.0, "max"),
    ("2x2d step p50 (us)", "avoider_step_us.2x2d.p50", 200.0, "max"),
    ("2x2d step p99 (us)", "avoider_step_us.2x2d.p99", 500.0, "max"),
    ("3d step p50 (us)", "avoider_step_us.3d.p50", 1000.0, "max"),
    ("128x512 step p99 (us)", "scaling.beams.cases.128.step_us.p99", 20000.0, "max"),
    ("growth exponent vs cells (bins)", "scaling.bins.exponent_2x2d", 1.0, "max"),
    ("growth exponent vs cells (beams)", "scaling.beams.exponent_2x2d", 1.0, "max"),
    ("simulate_ping p50 (us)", "simulate_ping_us.p50", 2000.0, "max"),
    ("closed-loop real-time factor", "closed_loop_realtime_factor", 100.0, "min"),
    ("import onboard core (s)", "import_s.onboard_core", 0.5, "max"),
)


@dataclass(frozen=True)
class _Mode:
    name: str
    step_pings: int
    scaling_pings: int
    sim_pings: int
    closed_loop_s: float | None  # None: the scenario's own duration
    import_repeats: int
    oracles: bool
    quiet_pings: int = 300
    bins: tuple[int, ...] = (219, 438, 876)
    fan_bins: int = 512
    ros2_pings: int = 300
    live_pings: int = 200


_MODES = {
    "full": _Mode("full", 2000, 300, 500, None, 5, True),
    "quick": _Mode("quick", 1000, 40, 200, 20.0, 2, False, quiet_pings=100),
    # A smoke run: small grids stand in for the scaling cases (keys differ accordingly).
    "tiny": _Mode(
        "tiny",
        12,
        4,
        6,
        1.0,
        1,
        False,
        quiet_pings=20,
        bins=(16, 32, 64),
        fan_bins=16,
        ros2_pings=5,
        live_pings=5,
    ),
}


# ----------------------------------------------------------------------- simulator
def bench_simulate(n_pings: int, progress: Progress | None) -> dict[str, Any]:
    """One ping of the prototype in the field-trial world, attitude changing every ping."""
    from fewbeam.simulate import PingSimulator, Pose, SonarAcoustics
    from fewbeam.world import claytor_world

    geometry = SonarGeometry.paper_9beam()
    world = claytor_world(1)
    sim = PingSimulator(geometry, SonarAcoustics(), world)
    # Check: at a fixed pose, the mean intensity of many pings is the expected level.
    pose = Pose(np.array([-30.0, 0.0, 10.0]))
    rng = np.random.default_rng(0)
    expected = sim.expected_levels(pose, 0.0)
    n_check = 200
    acc = np.zeros((geometry.n_beams, geometry.n_bins))
    for _ in range(n_check):
        ping = sim.simulate_ping(pose, 0.0, rng)
        check(ping.level_db.shape == (geometry.n_beams, geometry.n_bins), "ping shape")
        acc += 10.0 ** (ping.level_db / 10.0)
    mean_db = 10.0 * np.log10(acc / n_check)
    total = expected.total_db
    ok = np.isfinite(total)
    bias_db = float(np.mean(mean_db[ok] - total[ok]))
    # Mean of n exponentials: the dB bias over ~2,000 cells is ~0 +- 0.01 dB.
    check(abs(bias_db) < 0.1, f"simulated pings' mean is {bias_db:+.3f} dB off the expected levels")
    centre = int(np.argmin([abs(b.azimuth_rad) + abs(b.elevation_rad) for b in geometry.beams]))
    check(bool(np.isfinite(expected.echo_db[centre]).any()), "the float's echo is missing")
    if progress:
        progress("simulate_ping")
    times = np.empty(n_pings)
    rng = np.random.default_rng(1)
    for i in range(-10, n_pings):  # 10 warm-up pings
        pose = Pose(
            np.array([-45.0 + 0.15 * i, 0.0, 10.0]),
            roll_rad=0.01 * math.sin(0.3 * i),
            pitch_rad=0.01 * math.cos(0.2 * i),
        )
        t0 = time.perf_counter()
        sim.simulate_ping(pose, 0.1 * max(i, 0), rng)
        if i >= 0:
            times[i] = time.perf_counter() - t0
    out: dict[str, Any] = stats_us(times)
    out["check_mean_bias_db"] = bias_db
    return out


# --------------------------------------------------------------------- closed loop
def bench_closed_loop(duration_s: float | None, progress: Progress | None) -> dict[str, Any]:
    """The ``claytor`` scenario (shortened to ``duration_s`` when given), wall and CPU time."""
    from fewbeam.scenario import build_run_setup, load_scenario, run_closed_loop, run_metrics

    setup = build_run_setup(load_scenario("claytor"))
    if duration_s is not None:
        setup = dataclasses.replace(setup, duration_s=min(duration_s, setup.duration_s))
    if progress:
        progress(f"closed loop claytor, {setup.duration_s:g} s of mission")
    w0, c0 = time.perf_counter(), time.process_time()
    record = run_closed_loop(setup)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    metrics = run_metrics(record)
    check(not metrics["collided"], "the claytor run collided")
    first = metrics.get("first_takeover_range_m")
    check(first is None or first > 10.0, f"claytor: first takeover at {first} m (< 10 m)")
    mission_s = record.n_pings * setup.geometry.ping_interval_s
    return {
        "mission_s": mission_s,
        "n_pings": record.n_pings,
        "wall_s": wall,
        "process_s": cpu,
        "realtime_factor_wall": mission_s / wall,
        "realtime_factor_cpu": mission_s / cpu,
        "per_ping_ms": wall / record.n_pings * 1e3,
        "collided": bool(metrics["collided"]),
        "first_takeover_range_m": first,
        "shortened": duration_s is not None,
    }


# ------------------------------------------------------------------------- scaling
def _exponent(cells: list[int], us: list[float]) -> float:
    slope, _ = np.polyfit(np.log(cells), np.log(us), 1)
    return float(slope)


#: The scaling cases' navigation wanders a tenth as fast, without sway (new speeds and yaw
#: rates every ping, but fewer lattice corners to build operators for on large grids).
_SCALING_WALK = 0.1


def bench_scaling(mode: _Mode, progress: Progress | None) -> dict[str, Any]:
    """The step for 219/438/876 bins (2 × 2-D and 3-D) and 9/33/128-beam fans (2 × 2-D)."""
    base = SonarGeometry.paper_9beam()
    bins: dict[str, Any] = {"cases": {}}
    for n_bins in mode.bins:
        row = {}
        g_bins = base.with_bins(n_bins)  # the same 50 m in finer bins
        for rep in ("2x2d", "3d"):
            r = bench_avoider(
                g_bins,
                rep,
                mode.scaling_pings,
                with_checks=False,
                progress=progress,
                walk=_SCALING_WALK,
                sway=False,
            )
            row[rep] = {
                "n_cells": r["n_cells"],
                "step_us": r["step_us"],
                "propagate_plus_update_us": r["parts_us"]["propagate_plus_update"],
            }
        bins["cases"][str(n_bins)] = row
    for rep in ("2x2d", "3d"):
        cells = [bins["cases"][k][rep]["n_cells"] for k in bins["cases"]]
        bins[f"exponent_{rep}"] = _exponent(
            cells, [bins["cases"][k][rep]["step_us"]["p50"] for k in bins["cases"]]
        )
        bins[f"exponent_propagate_plus_update_{rep}"] = _exponent(
            cells,
            [bins["cases"][k][rep]["propagate_plus_update_us"]["p50"] for k in bins["cases"]],
        )
    beams: dict[str, Any] = {"cases": {}}
    for n_beams in (9, 33, 128):
        g = SonarGeometry.uniform_fan(n_beams, n_bins=mode.fan_bins)
        r = bench_avoider(
            g,
            "2x2d",
            mode.scaling_pings,
            with_checks=False,
            progress=progress,
            walk=_SCALING_WALK,
            sway=False,
        )
        beams["cases"][str(n_beams)] = {
            "geometry": r["geometry"],
            "n_cells": r["n_cells"],
            "step_us": r["step_us"],
            "propagate_plus_update_us": r["parts_us"]["propagate_plus_update"],
            "decision_us": r["parts_us"]["decision"],
        }
    cells = [beams["cases"][k]["n_cells"] for k in beams["cases"]]
    beams["exponent_2x2d"] = _exponent(
        cells, [beams["cases"][k]["step_us"]["p50"] for k in beams["cases"]]
    )
    beams["layout"] = f"SonarGeometry.uniform_fan(n, n_bins={mode.fan_bins}), 2x2d map"
    return {"bins": bins, "beams": beams}


# ---------------------------------------------------------------------------- goals
def _lookup(results: Mapping[str, Any], path: str) -> float | None:
    node: Any = results
    for part in path.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return float(node) if isinstance(node, int | float) else None


def _goals(results: Mapping[str, Any]) -> list[dict[str, Any]]:
    out = []
    for name, path, bound, kind in GOALS:
        value = _lookup(results, path)
        met = None if value is None else (value <= bound if kind == "max" else value >= bound)
        out.append(
            {"goal": name, "key": path, "value": value, "bound": bound, "kind": kind, "met": met}
        )
    return out


# ----------------------------------------------------------------------------- main
def run_benchmarks(
    quick: bool = False,
    json_path: str | os.PathLike[str] | None = None,
    progress: Progress | None = None,
    *,
    tiny: bool = False,
) -> BenchReport:
    """Run the benchmark suite and return (and optionally save) its report.

    Parameters
    ----------
    quick
        A short run (under 30 s here): fewer pings in the scaling cases, a 30 s piece of
        the ``claytor`` mission. The prototype's step is still timed over 1,000 pings.
    json_path
        Also write the results there as JSON.
    progress
        Called with a short description as each case starts.
    tiny
        A smoke run of a few pings per case (for tests): every key is present, the
        figures mean nothing.

    Returns
    -------
    BenchReport

    Raises
    ------
    BenchmarkCheckError
        A case's result disagreed with its reference.
    """
    mode = _MODES["tiny" if tiny else "quick" if quick else "full"]
    t_start = time.perf_counter()
    results: dict[str, Any] = {"mode": mode.name, "machine": machine_info()}
    geometry = SonarGeometry.paper_9beam()
    results["checks"] = {}
    steps: dict[str, Any] = {}
    parts: dict[str, Any] = {}
    speedups: dict[str, Any] = {}
    for rep in ("2x2d", "3d"):
        if progress:
            progress(f"scripted approach check ({rep})")
        results["checks"][f"scripted_approach_{rep}"] = check_scripted_approach(
            geometry, rep, mode.quiet_pings
        )
        r = bench_avoider(
            geometry,
            rep,
            mode.step_pings,
            with_oracles=mode.oracles,
            progress=progress,
            cache_miss=True,
        )
        results["checks"][f"parts_vs_oracles_{rep}"] = r["checks"]
        steps[rep] = r["step_us"]
        parts[rep] = {k: {q: v[q] for q in ("p50", "p99", "max")} for k, v in r["parts_us"].items()}
        parts[rep]["cache"] = r["cache"]
        parts[rep]["cache_miss_ms"] = r["cache_miss_ms"]
        if "oracle_speedup" in r:
            speedups[rep] = r["oracle_speedup"]
    results["avoider_step_us"] = steps
    results["avoider_parts_us"] = parts
    results["oracle_speedup"] = speedups
    results["simulate_ping_us"] = bench_simulate(mode.sim_pings, progress)
    loop = bench_closed_loop(mode.closed_loop_s, progress)
    results["closed_loop"] = loop
    results["closed_loop_realtime_factor"] = loop["realtime_factor_wall"]
    results["scaling"] = bench_scaling(mode, progress)
    results["ros2_latency"] = bench_ros2(mode.ros2_pings, progress)
    results["live_loop_latency"] = bench_live_loop(mode.live_pings, progress)
    if progress:
        progress("import times")
    results["import_s"] = bench_imports(mode.import_repeats)
    results["goals"] = _goals(results)
    results["machine"]["load_average_after"] = [
        round(x, 2) for x in (os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3)
    ]
    results["elapsed_s"] = time.perf_counter() - t_start
    report = BenchReport(results)
    if json_path is not None:
        Path(json_path).write_text(report.to_json() + "\n", encoding="utf-8")
    return report


def _live_case(name: str, n_pings: int, progress: Progress | None) -> dict[str, Any]:
    """A latency case of :mod:`fewbeam.bench._ros2`; ``{"skipped": reason}`` without the
    ``live`` extra (cyclonedds)."""
    try:
        from fewbeam.bench import _ros2
    except ImportError as exc:
        return {"skipped": f"the live extra (cyclonedds) is not installed ({exc})"}
    case: Callable[[int, Progress | None], dict[str, Any]] = getattr(_ros2, name)
    return case(n_pings, progress)


def bench_ros2(n_pings: int, progress: Progress | None) -> dict[str, Any]:
    """Ping in → decision out over loopback ROS 2, wired by hand (``fewbeam.live``)."""
    return _live_case("bench_ros2_latency", n_pings, progress)


def bench_live_loop(n_pings: int, progress: Progress | None) -> dict[str, Any]:
    """Ping in → decision out through ``fewbeam live``'s loop over loopback ROS 2."""
    return _live_case("bench_live_loop_latency", n_pings, progress)
