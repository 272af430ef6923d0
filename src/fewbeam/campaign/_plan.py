"""From a campaign to its runs: cells, seeds, encounters, closed-loop setups (private module).

Numbering and seeds (``docs/campaigns.md``):

- **cells** are the product of the grid factors in the canonical order of
  :data:`~fewbeam.campaign._config.FACTORS`, the last factor varying fastest;
- run ``index = cell * encounters_per_cell + encounter``; its id is ``cCCCC-eEEEEE``;
- run ``index`` owns child ``index`` of ``numpy.random.SeedSequence(master_seed)``, i.e.
  ``SeedSequence(master_seed).spawn(n_runs)[index]``. Its child ``(index, 1)`` gives the
  closed loop's seed (sonar fading, vehicle and navigation noise, world drift). Its child
  ``(index, 0)`` draws the random factors and the encounter geometry — unless
  ``paired_encounters`` is on, in which case the draws come from child ``(encounter, 0)``,
  so that every cell meets the same obstacles (common random numbers) while the noise stays
  each run's own.

A run is therefore a pure function of ``(campaign, index)``: the same in any process, in
any order, with any number of workers.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from fewbeam.campaign._config import FACTORS, Campaign, ChoiceDraw
from fewbeam.campaign._load import HULL_RADIUS_M, campaign_source
from fewbeam.errors import CampaignError
from fewbeam.scenario._config_build import build_run_setup
from fewbeam.scenario._config_load import scenario_from_dict
from fewbeam.scenario._runner import RunSetup
from fewbeam.vehicle import AvoidanceHelm, Setpoints, VehicleState

__all__ = [
    "ACCEPTANCE_RADIUS_M",
    "Encounter",
    "PassiveHelm",
    "RunSpec",
    "build_setup",
    "cell_values",
    "parse_run_id",
    "run_id",
    "run_spec",
    "scenario_table",
    "straight_path_clearance_m",
]


#: Acceptance radius of the transect's last waypoint (m). The waypoint is put this far
#: beyond ``run_past_m``, so a run ends once the vehicle is ``run_past_m`` past the obstacle.
ACCEPTANCE_RADIUS_M = 2.0


def run_id(cell: int, encounter: int) -> str:
    """The id of a run: ``cCCCC-eEEEEE``.

    >>> run_id(3, 42)
    'c0003-e000042'
    """
    return f"c{cell:04d}-e{encounter:06d}"


def parse_run_id(campaign: Campaign, text: str) -> int:
    """The run index of a run id (or of a plain index given as text).

    Raises
    ------
    CampaignError
        Not a run id of this campaign.

    >>> from fewbeam.campaign._load import load_campaign
    >>> parse_run_id(load_campaign("beams"), "c0001-e000002")
    202
    """
    n_enc = campaign.campaign.encounters_per_cell
    try:
        if text.isdigit():
            index = int(text)
        else:
            c_part, e_part = text.split("-")
            if not (c_part.startswith("c") and e_part.startswith("e")):
                raise ValueError(text)
            cell, enc = int(c_part[1:]), int(e_part[1:])
            if enc >= n_enc:
                raise ValueError(text)
            index = cell * n_enc + enc
    except ValueError:
        raise CampaignError(f"run {text!r}: expected a run id 'cCCCC-eEEEEE' or an index") from None
    if not 0 <= index < campaign.n_runs:
        raise CampaignError(
            f"run {text!r}: expected an index in [0, {campaign.n_runs}) for campaign "
            f"{campaign.campaign.name!r}"
        )
    return index


def cell_values(campaign: Campaign, cell: int) -> dict[str, Any]:
    """The grid factors' values of a cell, in canonical order."""
    grid = campaign.grid_factors
    sizes = [len(v) for v in grid.values()]
    out: dict[str, Any] = {}
    rest = cell
    for (name, values), n in zip(reversed(grid.items()), reversed(sizes), strict=True):
        out[name] = values[rest % n]
        rest //= n
    return {k: out[k] for k in grid}


@dataclass(frozen=True)
class Encounter:
    """Where the obstacle, the clutter and the boat are, relative to the track.

    The track runs north from the origin at ``depth_m``; offsets are east (lateral,
    positive to starboard) and down (vertical) of the track. ``on_track`` is the drawn
    category; whether the straight path actually touches the obstacle is
    :func:`straight_path_clearance_m`.
    """

    range_m: float
    lateral_m: float
    vertical_m: float
    on_track: bool
    clutter_ned_m: tuple[tuple[float, float, float], ...]
    boat_crossing_north_m: float | None
    boat_crossing_time_s: float | None


@dataclass(frozen=True)
class RunSpec:
    """Everything that defines one run: where it sits and what it meets."""

    index: int
    cell: int
    encounter_index: int
    run_id: str
    master_seed: int
    draw_key: tuple[int, ...]
    run_seed: int
    factors: dict[str, Any]
    encounter: Encounter


def _draw(draw: Any, rng: np.random.Generator) -> Any:
    if isinstance(draw, ChoiceDraw) or draw.choice is not None:
        options = draw.choice
        return options[int(rng.integers(len(options)))]
    lo, hi = draw.uniform
    return float(rng.uniform(float(lo), float(hi)))


def _effective(campaign: Campaign, name: str) -> Any:
    table, key = FACTORS[name]
    return getattr(getattr(campaign, table), key)


def run_spec(campaign: Campaign, index: int) -> RunSpec:
    """The run of a campaign with this index (see the module docstring for the order).

    Examples
    --------
    >>> from fewbeam.campaign._load import load_campaign
    >>> c = load_campaign("beams")
    >>> s = run_spec(c, 201)
    >>> s.run_id, s.factors["layout"], s.encounter == run_spec(c, 1).encounter
    ('c0001-e000001', 'h3', True)
    """
    if not 0 <= index < campaign.n_runs:
        raise CampaignError(f"run index {index}: expected one in [0, {campaign.n_runs})")
    n_enc = campaign.campaign.encounters_per_cell
    cell, enc = divmod(index, n_enc)
    master = campaign.campaign.master_seed
    draw_key = (enc, 0) if campaign.campaign.paired_encounters else (index, 0)
    rng = np.random.default_rng(np.random.SeedSequence(master, spawn_key=draw_key))
    state = np.random.SeedSequence(master, spawn_key=(index, 1)).generate_state(2, np.uint32)
    run_seed = (int(state[0]) << 31) ^ int(state[1])
    factors = {name: _effective(campaign, name) for name in FACTORS}
    factors.update(cell_values(campaign, cell))
    for name, draw in campaign.random_factors.items():
        factors[name] = _draw(draw, rng)
    encounter = _encounter(campaign, factors, rng)
    return RunSpec(
        index=index,
        cell=cell,
        encounter_index=enc,
        run_id=run_id(cell, enc),
        master_seed=master,
        draw_key=draw_key,
        run_seed=run_seed,
        factors=factors,
        encounter=encounter,
    )


def _encounter(campaign: Campaign, factors: dict[str, Any], rng: np.random.Generator) -> Encounter:
    """Draw the encounter: range, side, offsets, clutter, boat (in this order)."""
    e, b = campaign.encounter, campaign.base
    rng_range = float(rng.uniform(*e.range_m))
    on_track = bool(rng.random() < float(factors["on_track_fraction"]))
    side = 1.0 if rng.random() < 0.5 else -1.0
    if on_track:
        off = e.on_track_offset_m
        lateral = float(rng.uniform(-off, off)) if off > 0 else 0.0
        vertical = float(rng.uniform(-off, off)) if off > 0 else 0.0
    else:
        lateral = side * float(rng.uniform(*e.miss_lateral_m))
        vertical = float(rng.uniform(-e.miss_vertical_m[1], e.miss_vertical_m[1]))
        if abs(vertical) < e.miss_vertical_m[0]:
            vertical = math.copysign(e.miss_vertical_m[0], vertical or 1.0)
    clutter = []
    top, bottom = 1.0, b.lake_depth_m - 1.0
    for _ in range(e.clutter_count):
        north = float(rng.uniform(5.0, e.range_m[1] + e.run_past_m))
        east = (1.0 if rng.random() < 0.5 else -1.0) * float(
            rng.uniform(e.clutter_min_offset_m, e.clutter_max_offset_m)
        )
        down = float(np.clip(b.depth_m + rng.uniform(-3.0, 3.0), top, bottom))
        clutter.append((north, east, down))
    boat_north = boat_time = None
    if bool(factors["boats"]):
        boat_north = float(rng.uniform(0.0, rng_range))
        boat_time = float(rng.uniform(0.0, _duration_s(campaign, factors, rng_range)))
    return Encounter(
        range_m=rng_range,
        lateral_m=lateral,
        vertical_m=vertical,
        on_track=on_track,
        clutter_ned_m=tuple(clutter),
        boat_crossing_north_m=boat_north,
        boat_crossing_time_s=boat_time,
    )


def _duration_s(campaign: Campaign, factors: dict[str, Any], range_m: float) -> float:
    """Run length: to ``run_past_m`` beyond the obstacle plus 50 %, capped by the base."""
    speed = float(factors["speed_mps"])
    natural = 1.5 * (range_m + campaign.encounter.run_past_m + ACCEPTANCE_RADIUS_M) / speed + 5.0
    return min(campaign.base.duration_s, natural)


def _layout_table(layout: str) -> dict[str, Any]:
    if layout == "single":
        return {"layout": "single_beam"}
    if layout in ("h3", "h5"):
        return {"layout": "horizontal_fan", "n_beams": int(layout[1])}
    if layout == "cross9":
        return {"layout": "paper_9beam"}
    return {"layout": "uniform_fan", "n_beams": int(layout[3:])}


def _obstacle_table(spec: RunSpec, campaign: Campaign) -> dict[str, Any]:
    f, enc, b = spec.factors, spec.encounter, campaign.base
    kind, size = str(f["target_kind"]), float(f["target_size_m"])
    ts = f["target_ts_db"]
    centre = [enc.range_m, enc.lateral_m, b.depth_m + enc.vertical_m]
    if kind == "sphere":
        out: dict[str, Any] = {"kind": "sphere", "centre_ned_m": centre, "radius_m": size}
        if ts is not None:
            out["ts_db"] = float(ts)
        return out
    if kind == "cylinder":
        out = {"kind": "cylinder", "centre_ned_m": centre, "length_m": 2.0, "radius_m": size}
        if ts is not None:
            out["ts_broadside_db"] = float(ts)
        return out
    if kind == "box":
        out = {"kind": "box", "centre_ned_m": centre, "size_m": [2 * size] * 3}
        if ts is not None:
            out["ts_db"] = float(ts)
        return out
    length = 1.5
    tether = b.lake_depth_m - centre[2] - 0.5 * length
    out = {
        "kind": "tethered_float",
        "anchor_ned_m": [centre[0], centre[1], b.lake_depth_m],
        "tether_m": tether,
        "length_m": length,
        "radius_m": size,
    }
    if ts is not None:
        out["ts_db"] = float(ts)
    return out


def scenario_table(campaign: Campaign, spec: RunSpec) -> dict[str, Any]:
    """The scenario file (as a table) that a run is: validated by the scenario loader."""
    f, enc, b, e = spec.factors, spec.encounter, campaign.base, campaign.encounter
    speed, depth = float(f["speed_mps"]), b.depth_m
    end = enc.range_m + e.run_past_m + ACCEPTANCE_RADIUS_M
    targets = [_obstacle_table(spec, campaign)]
    targets += [
        {
            "kind": "sphere",
            "centre_ned_m": list(p),
            "radius_m": e.clutter_radius_m,
            "ts_db": e.clutter_ts_db,
        }
        for p in enc.clutter_ned_m
    ]
    boats = []
    if enc.boat_crossing_north_m is not None and enc.boat_crossing_time_s is not None:
        half = 150.0
        boats.append(
            {
                "waypoints_ne_m": [
                    [enc.boat_crossing_north_m, -half],
                    [enc.boat_crossing_north_m, half],
                ],
                "speed_mps": e.boat_speed_mps,
                "start_time_s": enc.boat_crossing_time_s - half / e.boat_speed_mps,
                "source_level_1khz_db": e.boat_source_level_1khz_db,
            }
        )
    avoider = campaign.avoider.model_dump(mode="json", exclude_none=True)
    for name in ("sensitivity_db", "c_d", "waypoint_cost_c", "risk_tolerance"):
        avoider[name] = float(f[name])
    sonar = _layout_table(str(f["layout"]))
    sonar["n_bins"] = b.n_bins
    sonar["max_range_m"] = b.max_range_m
    sonar["acoustics"] = {
        "frequency_hz": float(f["frequency_hz"]),
        "source_level_db": b.source_level_db,
    }
    return {
        "scenario": {
            "name": f"{campaign.campaign.name}-{spec.run_id}",
            "seed": spec.run_seed,
            "duration_s": _duration_s(campaign, f, enc.range_m),
            "ping_interval_s": b.ping_interval_s,
            "dynamics_step_s": b.dynamics_step_s,
        },
        "water": {"temperature_c": float(f["water_temperature_c"])},
        "lake": {"bottom_depth_m": b.lake_depth_m},
        "surface": {"wind_speed_mps": b.wind_speed_mps},
        "targets": targets,
        "boats": boats,
        "vehicle": {
            "model": b.vehicle,
            "depth_m": depth,
            "speed_mps": speed,
            "hull_radius_m": HULL_RADIUS_M[b.vehicle],
        },
        "sonar": sonar,
        "avoider": avoider,
        "mission": {
            "kind": "waypoints",
            "waypoints_ned_m": [[0.0, 0.0, depth], [end, 0.0, depth]],
            "speed_mps": speed,
            "acceptance_radius_m": ACCEPTANCE_RADIUS_M,
        },
        "metrics": {"corridor_half_width_m": b.corridor_half_width_m},
    }


class PassiveHelm(AvoidanceHelm):
    """A helm that ignores the avoider: the mission's set-points always pass through.

    Used when ``campaign.avoidance = false``: the avoider still runs and its decisions are
    recorded (so detections are measured), but the vehicle never obeys them.

    >>> helm = PassiveHelm()
    >>> s = VehicleState.initial([0, 0, 10], 0.0, 1.5)
    >>> mission = Setpoints(heading_rad=0.0, depth_m=10.0, speed_mps=1.5)
    >>> helm.setpoints(mission, s, "left", True) == mission
    True
    """

    def setpoints(
        self,
        mission_setpoints: Setpoints,
        state: VehicleState,
        action: str,
        takeover: bool,
        *,
        altitude_m: float | None = None,
    ) -> Setpoints:
        """The mission's set-points, whatever the avoider decided."""
        return super().setpoints(mission_setpoints, state, "straight", False, altitude_m=altitude_m)


def build_setup(campaign: Campaign, spec: RunSpec) -> RunSetup:
    """The closed-loop setup of a run (through the scenario loader and builders)."""
    source = f"{campaign_source(campaign)} run {spec.run_id}"
    sc = scenario_from_dict(scenario_table(campaign, spec), source)
    setup = build_run_setup(sc)
    avoider = setup.avoider.replace(**{"motion.displacement_step_m": campaign.base.motion_step_m})
    changes: dict[str, Any] = {"avoider": avoider}
    if not campaign.campaign.avoidance:
        h = setup.helm
        changes["helm"] = PassiveHelm(
            heading_offset_rad=h.heading_offset_rad,
            depth_offset_m=h.depth_offset_m,
            min_depth_m=h.min_depth_m,
            min_altitude_m=h.min_altitude_m,
            max_depth_m=h.max_depth_m,
        )
    return dataclasses.replace(setup, **changes)


def straight_path_clearance_m(setup: RunSetup, step_m: float = 0.02) -> float:
    """Clearance of the hull to the obstacle (target 0) if the vehicle held its track (m).

    The hull sweeps a cylinder of ``hull_radius_m`` about the straight track, so the
    clearance is the obstacle's smallest signed distance to the track's axis, less the
    hull radius, sampled every ``step_m`` near the obstacle (a drifting float is taken at
    the time the vehicle passes). Negative or zero: the vehicle would collide without
    avoiding.
    """
    start = setup.initial_state.position_ned_m
    end = setup.mission.waypoints[-1]
    target = setup.world.targets[0]
    centre = target.centre_at(0.0)
    axis = end - start
    length = float(np.linalg.norm(axis))
    unit = axis / length
    along = float(np.dot(centre - start, unit))
    s = np.arange(max(0.0, along - 6.0), min(length, along + 6.0) + step_m, step_m)
    points = start[None, :] + s[:, None] * unit[None, :]
    speed = max(setup.mission.speed_mps, 1e-6)
    distances = [
        float(np.min(target.signed_distance_m(chunk, float(np.mean(times)))))
        for chunk, times in zip(
            np.array_split(points, max(1, len(points) // 50)),
            np.array_split(s / speed, max(1, len(points) // 50)),
            strict=True,
        )
    ]
    return min(distances) - setup.hull_radius_m
