"""What a closed-loop run leaves on disk: ``run.nc``, ``summary.json`` and figures."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from fewbeam import __version__
from fewbeam.health import HEALTH_FLAG_NAMES
from fewbeam.io import (
    Avoidance,
    Environment,
    Navigation,
    Provenance,
    RunLog,
    Truth,
    write_json_atomic,
    write_run_log,
)
from fewbeam.scenario._figures import RunFigures
from fewbeam.scenario._metrics import run_metrics
from fewbeam.scenario._runner import RunRecord
from fewbeam.settings import settings_json

__all__ = ["HEALTH_FLAG_NAMES", "record_to_run_log", "settings_json", "write_run_outputs"]


def record_to_run_log(record: RunRecord, *, created_utc: str) -> RunLog:
    """The run as a :class:`fewbeam.io.RunLog` (pings, navigation, decisions, truth)."""
    setup = record.setup
    t = record.ping_time_s
    roll, pitch, yaw = record.euler_rad.T
    u, v, w = record.velocity_body_mps.T
    _, q, r = record.rates_body_rps.T
    navigation = Navigation(
        t_s=t,
        north_m=record.position_ned_m[:, 0],
        east_m=record.position_ned_m[:, 1],
        depth_m=record.position_ned_m[:, 2],
        roll_rad=roll,
        pitch_rad=pitch,
        heading_rad=yaw,
        speed_mps=u,
        sway_mps=v,
        heave_mps=w,
        yaw_rate_rps=r,
        pitch_rate_rps=q,
        altitude_m=record.altitude_m,
    )
    names = record.action_names
    decisions = record.decisions
    avoidance = Avoidance(
        action_names=names,
        action=tuple(d.action for d in decisions),
        takeover=np.array([d.takeover for d in decisions], dtype=np.bool_),
        best_action=tuple(d.best_action for d in decisions),
        collision_probability=np.array(
            [[d.collision_probability[a] for a in names] for d in decisions]
        ),
        expected_loss=np.array([[d.expected_loss[a] for a in names] for d in decisions]),
        health=np.array([int(d.health.flags) for d in decisions], dtype=np.uint32),
        health_flag_names=HEALTH_FLAG_NAMES,
        settings_json=settings_json(setup.avoider),
    )
    world = setup.world
    truth = Truth(
        target_names=tuple(f"{type(tg).__name__.lower()}{k}" for k, tg in enumerate(world.targets)),
        target_kinds=tuple(type(tg).__name__ for tg in world.targets),
        target_position_ned_m=record.target_position_ned_m,
        clearance_m=record.clearance_m,
        target_clearance_m=record.target_clearance_m,
    )
    depth = float(np.median(record.position_ned_m[:, 2]))
    water = world.water
    temperature = float(water.temperature_at(depth))
    environment = Environment(
        sound_speed_mps=float(water.sound_speed_mps(depth)),
        absorption_db_per_km=1e3
        * float(water.absorption_db_per_m(setup.acoustics.frequency_hz, depth)),
        temperature_c=temperature,
        salinity_psu=float(water.salinity_ppt),
        frequency_hz=float(setup.acoustics.frequency_hz),
    )
    provenance = Provenance(
        fewbeam_version=__version__,
        source=setup.name,
        created_utc=created_utc,
        configuration_json=setup.configuration_json,
        seed=setup.seed,
    )
    return RunLog(
        geometry=setup.geometry,
        ping_time_s=t,
        navigation=navigation,
        provenance=provenance,
        level_db=record.level_db,
        environment=environment,
        avoidance=avoidance,
        truth=truth,
    )


def write_run_outputs(
    record: RunRecord,
    out_dir: str | Path,
    *,
    created_utc: str,
    figures: RunFigures | None = None,
) -> dict[str, Any]:
    """Write ``run.nc``, the figures and ``summary.json`` into ``out_dir``; return the summary.

    Every file is written atomically; ``summary.json`` last, so its presence means the
    run's outputs are complete. The summary holds no wall-clock time: the same scenario
    and seed give the same summary, byte for byte.

    ``figures`` draws the figures (e.g. :func:`fewbeam.plots.run_figures`); without it
    there are none, and the summary's ``"figures"`` list is empty.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    log = record_to_run_log(record, created_utc=created_utc)
    write_run_log(out / "run.nc", log)
    figure_names: list[str] = []
    if figures is not None:
        figure_names = figures(
            log,
            out,
            occupancy=record.closest_approach_occupancy,
            occupancy_time_s=float(record.ping_time_s[record.closest_approach_index]),
            risk_tolerance=record.setup.avoider.decision.risk_tolerance,
        )
    summary: dict[str, Any] = {
        "scenario": record.setup.name,
        "seed": record.setup.seed,
        "fewbeam_version": __version__,
        **run_metrics(record),
        "figures": figure_names,
        "run_log": "run.nc",
    }
    write_json_atomic(out / "summary.json", summary)
    return summary
