"""Run functions and small campaigns for the campaign tests.

Dask pickles functions by reference: local workers find this module because
multiprocessing hands them the parent's ``sys.path``; separately started schedulers and
workers are given it in ``PYTHONPATH`` (see ``test_campaign_faults``).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from fewbeam.campaign import Campaign, RunSpec, campaign_from_dict

HERE = Path(__file__).resolve().parent


def toy_table(
    n_enc: int = 12, layouts: tuple[str, ...] = ("single", "h3"), **enc: Any
) -> dict[str, Any]:
    """A tiny campaign table: short encounters, few clutter targets."""
    encounter = {
        "range_m": [8.0, 10.0],
        "run_past_m": 3.0,
        "clutter_count": 0,
        "on_track_fraction": 0.5,
        "miss_lateral_m": [2.0, 4.0],
    }
    encounter.update(enc)
    return {
        "campaign": {
            "name": "toy",
            "master_seed": 7,
            "encounters_per_cell": n_enc,
            "avoidance": False,
        },
        "base": {"duration_s": 12.0, "motion_step_m": 0.05, "n_bins": 80, "max_range_m": 20.0},
        "avoider": {"horizon_s": 5.0},
        "encounter": encounter,
        "factors": {"grid": {"layout": list(layouts)}},
    }


def toy_campaign(
    n_enc: int = 12, layouts: tuple[str, ...] = ("single", "h3"), **enc: Any
) -> Campaign:
    return campaign_from_dict(toy_table(n_enc, layouts, **enc), "toy.toml")


def toy_run(campaign: Campaign, spec: RunSpec) -> dict[str, Any]:
    """A cheap deterministic stand-in for the closed loop (geometry + the run's seed)."""
    rng = np.random.default_rng(spec.run_seed)
    e = spec.encounter
    miss = float(np.hypot(e.lateral_m, e.vertical_m)) - 0.65
    return {
        "collided": bool(e.on_track),
        "straight_path_clearance_m": miss,
        "obstacle_clearance_m": miss,
        "min_clearance_m": miss,
        "first_takeover_range_m": float(rng.uniform(5.0, 20.0)),
        "false_alarm_count": int(rng.integers(0, 3)),
        "false_alarm_rate_per_min": float(rng.uniform(0.0, 1.0)),
        "n_pings": 100,
    }


def slow_toy_run(campaign: Campaign, spec: RunSpec) -> dict[str, Any]:
    time.sleep(0.1)
    return toy_run(campaign, spec)


@dataclass
class InterruptAfter:
    """Raises KeyboardInterrupt (as Ctrl-C would) at its (k+1)-th call, in this process."""

    k: int
    calls: int = 0

    def __call__(self, campaign: Campaign, spec: RunSpec) -> dict[str, Any]:
        self.calls += 1
        if self.calls > self.k:
            raise KeyboardInterrupt
        return toy_run(campaign, spec)


@dataclass(frozen=True)
class FailOn:
    """Raises ValueError on the given encounter indices."""

    encounters: tuple[int, ...]

    def __call__(self, campaign: Campaign, spec: RunSpec) -> dict[str, Any]:
        if spec.encounter_index in self.encounters:
            raise ValueError(f"injected failure at encounter {spec.encounter_index}")
        return toy_run(campaign, spec)


@dataclass(frozen=True)
class DieOnce:
    """Kills its worker process (os._exit) at run ``index``, once: a marker file says so."""

    index: int
    marker: str

    def __call__(self, campaign: Campaign, spec: RunSpec) -> dict[str, Any]:
        time.sleep(0.05)
        if spec.index == self.index and not os.path.exists(self.marker):
            Path(self.marker).write_text("died", encoding="utf-8")
            os._exit(17)
        return toy_run(campaign, spec)


def rows_without_wall_time(table: pa.Table) -> list[dict[str, Any]]:
    return table.drop(["wall_time_s", "cpu_time_s"]).to_pylist()
