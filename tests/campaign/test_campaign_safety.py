"""The safety campaign's pieces: the avoider and vehicle factors, fewer encounters per
value, the new obstacles, avoidability, the summary's targets, a tiny real campaign."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pytest
from campaign_helpers import toy_run, toy_table

from fewbeam.avoider import AvoiderConfig
from fewbeam.campaign import (
    SCHEMA,
    Campaign,
    PassiveHelm,
    build_setup,
    campaign_from_dict,
    load_campaign,
    parse_run_id,
    read_results,
    run_campaign,
    run_spec,
    straight_path_clearance_m,
)
from fewbeam.campaign._analysis import report_markdown
from fewbeam.campaign._avoidability import avoidability
from fewbeam.campaign._load import HULL_RADIUS_M
from fewbeam.campaign._plan import (
    cell_first_index,
    n_obstacle_targets,
    run_indices,
    run_location,
)
from fewbeam.campaign._safety import TARGETS, safety_markdown, safety_summary
from fewbeam.errors import ConfigError
from fewbeam.plots import campaign_figures
from fewbeam.scenario._metrics import side_reversals
from fewbeam.threshold import ThresholdConfig

pytestmark = pytest.mark.tools


def _avoiders_table(n_enc: int = 5, **per_value: int) -> dict[str, Any]:
    t = toy_table(n_enc=n_enc, layouts=("single",))
    t["campaign"]["avoidance"] = True
    t["factors"]["grid"] = {"avoider": ["default", "paper", "threshold"]}
    if per_value:
        t["campaign"]["encounters_per_value"] = {"avoider": per_value}
    return t


# ------------------------------------------------------------------------ the campaign
def test_safety_is_shipped_with_the_factors_of_issue_12() -> None:
    c = load_campaign("safety")
    grid = c.grid_factors
    assert grid["avoider"] == ("default", "paper", "threshold", "none")
    assert grid["vehicle"] == ("kinematic", "remus100")
    assert grid["speed_mps"] == (1.0, 1.5, 2.0)
    kinds = set(c.random_factors["target_kind"].choice or ())
    assert kinds == {"sphere", "piling", "piling_pair", "wall", "tethered_float"}
    assert set(c.random_factors["boats"].choice or ()) == {False, True}
    assert 0.0 < c.encounter.on_track_fraction < 1.0
    assert c.encounter.miss_lateral_m == (2.0, 8.0)
    sizes = dict(zip(grid["avoider"], c.cell_sizes[::6], strict=True))
    assert sizes["default"] > sizes["paper"] >= sizes["threshold"] > sizes["none"]
    assert c.n_runs == sum(c.cell_sizes)
    # The same first encounters in every cell (paired).
    assert run_spec(c, cell_first_index(c, 23)).encounter == run_spec(c, 0).encounter


# ------------------------------------------------------------ fewer encounters per value
def test_fewer_encounters_per_value_number_the_runs_through_the_cells() -> None:
    c = campaign_from_dict(_avoiders_table(5, paper=3, threshold=2), "toy.toml")
    assert c.cell_sizes == (5, 3, 2)
    assert c.n_runs == 10
    locations = [(cell, enc) for _, cell, enc in run_indices(c)]
    assert locations == [(0, e) for e in range(5)] + [(1, e) for e in range(3)] + [(2, 0), (2, 1)]
    for index, cell, enc in run_indices(c):
        assert run_location(c, index) == (cell, enc)
        spec = run_spec(c, index)
        assert (spec.cell, spec.encounter_index) == (cell, enc)
        assert parse_run_id(c, spec.run_id) == index
        # Paired: every cell meets encounter e's obstacle; the noise is the run's own.
        assert spec.encounter == run_spec(c, enc).encounter
    seeds = {run_spec(c, i).run_seed for i in range(c.n_runs)}
    assert len(seeds) == c.n_runs
    assert cell_first_index(c, 2) == 8
    with pytest.raises(Exception, match=r"c0001-e000003"):
        parse_run_id(c, "c0001-e000003")


def test_uneven_cells_run_once_and_resume(tmp_path: Path) -> None:
    c = campaign_from_dict(_avoiders_table(4, paper=2, threshold=1), "toy.toml")
    first = run_campaign(c, tmp_path, workers=0, run_function=toy_run, analyse=False)
    assert (first.n_runs, first.n_ran, first.complete) == (7, 7, True)
    ids = read_results(tmp_path).column("run_id").to_pylist()
    assert ids == [f"c0000-e{e:06d}" for e in range(4)] + [
        "c0001-e000000",
        "c0001-e000001",
        "c0002-e000000",
    ]
    again = run_campaign(c, tmp_path, workers=0, run_function=toy_run, analyse=False)
    assert again.n_ran == 0


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            {"campaign.encounters_per_value": {"avoider": {"papr": 3}}},
            r"toy\.toml: campaign\.encounters_per_value\.avoider\.papr: unknown key; "
            r"did you mean 'paper'\?",
        ),
        (
            {"campaign.encounters_per_value": {"vehicle": {"remus100": 3}}},
            r"campaign\.encounters_per_value\.vehicle: expected a factor of factors\.grid",
        ),
        (
            {"campaign.encounters_per_value": {"avoider": {"none": 3}}},
            r"campaign\.encounters_per_value\.avoider\.none: expected a value of "
            r"factors\.grid\.avoider \(default, paper, threshold\)",
        ),
        (
            {"campaign.encounters_per_value": {"avoider": {"paper": 9}}},
            r"campaign\.encounters_per_value\.avoider\.paper: expected at most "
            r"campaign\.encounters_per_cell = 5 \(got 9\)",
        ),
        (
            {"campaign.encounters_per_value": {"avoider": {"paper": 0}}},
            r"campaign\.encounters_per_value\.avoider\.paper: expected a value >= 1 \(got 0\)",
        ),
        (
            {"campaign.encounters_per_value": {"speed_mps": {"1.5": 3}}},
            r"campaign\.encounters_per_value\.speed_mps: unknown key",
        ),
        (
            {"factors.grid.avoider": ["default", "papers"]},
            r"factors\.grid\.avoider\[1\]: expected one of 'default', 'paper', 'threshold' "
            r"or 'none' \(got 'papers'\)",
        ),
        (
            {"factors.grid.vehicle": ["kinematic", "remus"]},
            r"factors\.grid\.vehicle\[1\]: expected one of 'kinematic' or 'remus100'",
        ),
        ({"avoider.kind": "threshold"}, r"avoider\.kind: expected 'fewbeam'"),
        (
            {
                "encounter.target_size_range_m": {"sphere": [0.2, 0.5]},
                "factors.random": {"target_size_m": {"uniform": [0.2, 0.4]}},
            },
            r"encounter\.target_size_range_m: expected either these size ranges or a "
            r"target_size_m factor",
        ),
        (
            {"encounter.target_size_range_m": {"wall": [30.0, 10.0]}},
            r"encounter\.target_size_range_m\.wall: expected \[low, high\] with low <= high",
        ),
        (
            {"encounter.pair_gap_fraction": [0.5, 1.0]},
            r"encounter\.pair_gap_fraction: expected a gap narrower than the hull's diameter",
        ),
        ({"encounter.target_kind": "pilings"}, r"encounter\.target_kind: expected one of"),
        ({"encounter.wall_max_angle_deg": 80.0}, r"encounter\.wall_max_angle_deg: .*<= 60"),
    ],
)
def test_new_keys_fail_in_one_line_naming_the_key(change: dict[str, Any], message: str) -> None:
    t = _avoiders_table(5)
    for dotted, value in change.items():
        head, _, key = dotted.rpartition(".")
        node = t
        for part in head.split("."):
            node = node.setdefault(part, {})
        node[key] = value
    with pytest.raises(ConfigError, match=message) as info:
        campaign_from_dict(t, "toy.toml")
    assert len(str(info.value).splitlines()) == 1


# ------------------------------------------------------------------------ the obstacles
def _kind_campaign(
    kind: str, vehicle: str = "kinematic", on_track: float = 1.0, **encounter: Any
) -> Campaign:
    t = toy_table(n_enc=8, layouts=("cross9",), on_track_fraction=on_track, **encounter)
    t["base"].update(vehicle=vehicle, max_range_m=50.0, n_bins=219)
    t["encounter"].update(
        target_kind=kind,
        range_m=[20.0, 30.0],
        target_size_range_m={
            "sphere": [0.15, 0.75],
            "piling": [0.1, 0.5],
            "piling_pair": [0.1, 0.5],
            "wall": [10.0, 60.0],
            "tethered_float": [0.035, 0.1],
        },
    )
    return campaign_from_dict(t, "kinds.toml")


@pytest.mark.parametrize("kind", ["sphere", "piling", "piling_pair", "wall", "tethered_float"])
@pytest.mark.parametrize("vehicle", ["kinematic", "remus100"])
def test_on_track_obstacles_are_hit_by_the_straight_path(kind: str, vehicle: str) -> None:
    c = _kind_campaign(kind, vehicle, on_track_offset_m=0.05)
    lo, hi = c.encounter.target_size_range_m.ranges()[kind]  # type: ignore[union-attr]
    for i in range(4):
        spec = run_spec(c, i)
        assert lo <= spec.encounter.size_m <= hi
        setup = build_setup(c, spec)
        n = n_obstacle_targets(c, spec)
        assert straight_path_clearance_m(setup, n_targets=n) <= 0.0
        targets = setup.world.targets[:n]
        centres = np.array([t.centre_at(0.0) for t in targets])
        columns = {(round(float(x), 6), round(float(y), 6)) for x, y, _ in centres}
        if kind in ("piling", "piling_pair", "wall"):
            # One target each, from the bottom through the surface: no way over or under
            # (the simulator hears every part of it: extended targets).
            assert n == (2 if kind == "piling_pair" else 1)
            lake = c.base.lake_depth_m
            for depth in np.linspace(0.2, lake - 0.2, 40):
                for target in targets:
                    centre = target.centre_at(0.0)
                    probe = np.array([float(centre[0]), float(centre[1]), depth])
                    assert float(target.signed_distance_m(probe)) <= 0.0
        if kind == "piling_pair":
            assert len(columns) == 2
            (_, e1), (_, e2) = columns
            gap = abs(e1 - e2) - 2.0 * spec.encounter.size_m
            assert 0.0 < gap < 2.0 * HULL_RADIUS_M[vehicle]


@pytest.mark.parametrize("kind", ["sphere", "piling", "piling_pair", "wall", "tethered_float"])
def test_off_track_obstacles_are_missed_by_the_straight_path(kind: str) -> None:
    off = _kind_campaign(kind, on_track=0.0, miss_lateral_m=[2.0, 8.0])
    for i in range(4):
        spec = run_spec(off, i)
        setup = build_setup(off, spec)
        n = n_obstacle_targets(off, spec)
        assert straight_path_clearance_m(setup, n_targets=n) > 0.0


def test_the_avoider_factor_builds_each_baseline() -> None:
    t = _avoiders_table(2)
    t["factors"]["grid"]["avoider"] = ["default", "paper", "threshold", "none"]
    c = campaign_from_dict(t, "toy.toml")
    setups = {
        name: build_setup(c, run_spec(c, cell_first_index(c, cell)))
        for cell, name in enumerate(("default", "paper", "threshold", "none"))
    }
    paper = AvoiderConfig.paper()
    for name, s in setups.items():
        m, d = s.avoider.measurement, s.avoider.decision
        is_paper = name == "paper"
        assert m.attribution == (paper.measurement.attribution if is_paper else "joint")
        assert d.a0 == (paper.decision.a0 if is_paper else "helm_plan")
        assert d.commit_side == (paper.decision.commit_side if is_paper else True)
        assert isinstance(s.threshold, ThresholdConfig) == (name == "threshold")
        assert isinstance(s.helm, PassiveHelm) == (name == "none")


# ---------------------------------------------------------------------- avoidability
def _sphere_setup(
    range_m: float,
    *,
    speed: float = 1.5,
    lateral: float = 0.0,
    radius: float = 0.5,
    ts_db: float | None = None,
) -> tuple[Any, int]:
    t = toy_table(n_enc=1, layouts=("cross9",), on_track_fraction=1.0 if lateral == 0 else 0.0)
    t["base"].update(max_range_m=50.0, n_bins=219, speed_mps=speed, duration_s=60.0)
    t["encounter"].update(
        range_m=[range_m, range_m],
        target_size_m=radius,
        miss_lateral_m=[abs(lateral) or 2.0, abs(lateral) or 2.0],
        miss_vertical_m=[0.0, 0.0],
    )
    if ts_db is not None:
        t["encounter"]["target_ts_db"] = ts_db
    c = campaign_from_dict(t, "avoid.toml")
    spec = run_spec(c, 0)
    return build_setup(c, spec), n_obstacle_targets(c, spec)


def test_a_bright_sphere_far_ahead_is_avoidable() -> None:
    setup, n = _sphere_setup(40.0)
    a = avoidability(setup, n, 7.0, 0.3)
    assert a.avoidable
    assert a.detection_range_m is not None
    assert a.detection_range_m >= a.required_range_m > 0.0
    # The turn needs at least the lead (latency and yaw lag) plus an arc's reach.
    radius = a.turn.radius_m
    clearance = 0.5 + setup.hull_radius_m + 0.3
    assert a.required_range_m > math.sqrt(2 * radius * clearance - clearance**2)
    faster, _ = _sphere_setup(40.0, speed=2.0)
    assert avoidability(faster, n, 7.0, 0.3).required_range_m > a.required_range_m


def test_a_sphere_too_close_to_turn_from_is_not_avoidable() -> None:
    setup, n = _sphere_setup(4.0)
    a = avoidability(setup, n, 7.0, 0.3)
    assert not a.avoidable
    assert a.detection_range_m is not None
    assert a.detection_range_m < a.required_range_m


def test_an_echo_below_the_sensitivity_is_not_avoidable() -> None:
    setup, n = _sphere_setup(30.0, ts_db=-100.0)  # an obstacle that hardly echoes
    a = avoidability(setup, n, 7.0, 0.3)
    assert not a.avoidable
    # Seen, if at all, only when it is far too late.
    assert a.detection_range_m is None or a.detection_range_m < 0.5 * a.required_range_m


def test_an_obstacle_the_straight_path_clears_needs_no_turn() -> None:
    setup, n = _sphere_setup(30.0, lateral=6.0)
    a = avoidability(setup, n, 60.0, 0.3)
    assert a.avoidable
    assert a.required_range_m == 0.0


def test_side_reversals_count_switches_within_one_avoidance() -> None:
    t = [0.0, 0.1, 0.2, 0.3, 0.4, 20.0, 20.1]
    acts = ["left", "straight", "right", "up", "left", "right", "right"]
    on = [True, True, True, True, True, True, True]
    # left->right, right->left (the straight and up between do not break it); 20 s later
    # a new avoidance to starboard is not a reversal.
    assert side_reversals(t, acts, on) == 2
    assert side_reversals(t, acts, [True, False, False, False, True, True, True]) == 0
    assert side_reversals([], [], []) == 0


# ------------------------------------------------------------------------ the summary
def _row(avoider: str, vehicle: str, speed: float, **kw: Any) -> dict[str, Any]:
    row: dict[str, Any] = dict.fromkeys(SCHEMA.names)
    row.update(
        avoider=avoider,
        vehicle=vehicle,
        speed_mps=speed,
        status="ok",
        avoidance=avoider != "none",
        collided=False,
        takeover_count=0,
        side_reversals=0,
        avoidable=True,
        straight_path_clearance_m=-0.2,
    )
    row.update(kw)
    return row


def _synthetic(default_hits: dict[tuple[str, float], int]) -> pa.Table:
    """600 avoidable on-track default runs (hits per cell as given), 300 off-track with 12
    manoeuvres, baselines at 20 %, and runs the summary must leave out."""
    rows = []
    for vehicle in ("kinematic", "remus100"):
        for speed in (1.0, 1.5, 2.0):
            hits = default_hits.get((vehicle, speed), 0)
            rows += [_row("default", vehicle, speed, collided=k < hits) for k in range(100)]
            rows += [
                _row(
                    "default",
                    vehicle,
                    speed,
                    straight_path_clearance_m=3.0,
                    takeover_count=int(k < 2),
                )
                for k in range(50)
            ]
            for other in ("paper", "threshold"):
                rows += [
                    _row(other, vehicle, speed, collided=k < 10, side_reversals=k % 3)
                    for k in range(50)
                ]
            rows += [_row("none", vehicle, speed, collided=True) for _ in range(5)]
            # Left out: not avoidable, a near miss the avoider swerved for, an error row.
            rows.append(_row("default", vehicle, speed, avoidable=False, collided=True))
            rows.append(
                _row("default", vehicle, speed, straight_path_clearance_m=0.1, takeover_count=1)
            )
            rows.append(_row("default", vehicle, speed, status="error", collided=True))
    return pa.Table.from_pylist(rows, schema=SCHEMA)


def test_the_targets_block_on_a_synthetic_table_is_met() -> None:
    s = safety_summary(_synthetic({("remus100", 2.0): 2}), margin_m=0.3)
    assert s["avoiders"] == ["default", "paper", "threshold", "none"]
    assert len(s["table"]) == 4 * 6
    cell = next(r for r in s["table"] if (r["avoider"], r["vehicle"]) == ("default", "remus100")
                and r["speed_mps"] == 2.0)  # fmt: skip
    assert cell["collision"]["n"] == 100
    assert cell["collision"]["count"] == 2
    assert cell["unavoidable_on_track"] == 1
    d = s["pooled"]["default"]
    assert (d["collision"]["count"], d["collision"]["n"]) == (2, 600)
    assert d["unnecessary_manoeuvre"]["count"] == 12
    assert d["unnecessary_manoeuvre"]["n"] == 300
    assert s["pooled"]["none"]["unnecessary_manoeuvre"]["count"] == 0
    targets = {t["id"]: t for t in s["targets"]}
    assert list(targets) == list(TARGETS)
    assert targets["pooled_rate"]["measured"] == pytest.approx(2 / 600, abs=1e-6)
    assert targets["worst_cell"]["measured"]["rate"] == pytest.approx(0.02)
    assert all(t["met"] is True for t in s["targets"])
    assert s["targets_met"]
    text = "\n".join(safety_markdown(s))
    assert "| default | remus100 | 2 | 0.020 [" in text
    assert text.count("| met |") == len(TARGETS)


def test_the_targets_block_says_what_is_missed() -> None:
    s = safety_summary(_synthetic({("kinematic", 1.0): 4, ("remus100", 1.5): 2}), margin_m=0.3)
    targets = {t["id"]: t["met"] for t in s["targets"]}
    assert targets["worst_cell"] is False  # 4 % in a cell
    assert targets["pooled_rate"] is True  # 6 / 600 = 1 %
    assert targets["pooled_upper"] is False  # the Wilson upper bound of 6 / 600 is 2.2 %
    assert targets["beats_paper"] is True  # 2.2 % < 11 %, paper's lower bound
    assert not s["targets_met"]
    only_default = _synthetic({}).filter(pa.compute.equal(pa.compute.field("avoider"), "default"))
    alone = {t["id"]: t["met"] for t in safety_summary(only_default, 0.3)["targets"]}
    assert alone["beats_paper"] is None
    assert alone["beats_threshold"] is None
    assert "not measured" in "\n".join(safety_markdown(safety_summary(only_default, 0.3)))


def test_a_missed_target_says_why() -> None:
    """Unnecessary manoeuvres above 10 % list their first takeovers' causes; two avoiders
    that both never collided cannot be told apart."""
    table = _synthetic({})
    rows = table.to_pylist()
    off = [r for r in rows if r["avoider"] == "default" and r["straight_path_clearance_m"] == 3.0]
    for k, r in enumerate(off[:60]):
        r["takeover_count"] = 1
        r["takeover_cause"] = ("centre_sector", "beside", "plan")[k % 3]
    for r in rows:
        if r["avoider"] == "threshold":
            r["collided"] = False
    s = safety_summary(pa.Table.from_pylist(rows, schema=SCHEMA), margin_m=0.3)
    targets = {t["id"]: t for t in s["targets"]}
    assert targets["unnecessary"]["met"] is False
    assert s["pooled"]["default"]["unnecessary_causes"] == {
        "plan": 20,
        "centre_sector": 20,
        "beside": 20,
    }
    assert "20 it lay in the centre sector" in targets["unnecessary"]["detail"]
    assert targets["beats_threshold"]["met"] is False
    assert "neither collided" in targets["beats_threshold"]["detail"]
    assert targets["beats_paper"]["detail"] == ""
    assert "neither collided" in "\n".join(safety_markdown(s))


# ------------------------------------------------------------------ a tiny real campaign
def test_a_tiny_safety_campaign_end_to_end(tmp_path: Path) -> None:
    t = toy_table(n_enc=2, layouts=("cross9",), on_track_fraction=1.0, on_track_offset_m=0.05)
    t["campaign"].update(
        name="tiny-safety",
        avoidance=True,
        encounters_per_value={"avoider": {"paper": 1, "threshold": 1, "none": 1}},
    )
    t["encounter"].update(
        range_m=[13.0, 15.0],
        target_kind="piling_pair",
        target_size_range_m={"piling_pair": [0.1, 0.15]},
    )
    t["factors"] = {"grid": {"avoider": ["default", "paper", "threshold", "none"]}}
    c = campaign_from_dict(t, "tiny.toml")
    result = run_campaign(c, tmp_path, workers=0, figures=campaign_figures)
    assert result.targets is not None
    assert sum(result.targets) == len(TARGETS)
    assert "safety targets:" in str(result)
    assert result.complete
    assert result.n_errors == 0
    assert result.n_runs == 5
    rows = read_results(tmp_path).to_pylist()
    for r in rows:
        assert r["status"] == "ok", r["error"]
        assert isinstance(r["avoidable"], bool)
        assert r["required_range_m"] is not None
        assert r["required_range_m"] > 0.0
        assert r["side_reversals"] is not None
        assert r["straight_path_clearance_m"] <= 0.0
        if r["takeover_count"]:  # a pair dead ahead: in the centre sector, or the plan's
            assert r["takeover_cause"] in ("centre_sector", "plan")
            assert abs(r["takeover_bearing_deg"]) < 45.0
        else:
            assert r["takeover_cause"] is None
    by = {(r["avoider"], r["encounter"]): r for r in rows}
    assert {r["avoider"] for r in rows} == {"default", "paper", "threshold", "none"}
    assert by[("none", 0)]["avoidance"] is False
    assert by[("default", 0)]["avoidance"] is True
    assert by[("none", 0)]["collided"]  # the helm ignored the avoider: into the pair
    for name in ("paper", "threshold", "none"):  # paired: the same obstacle
        assert by[(name, 0)]["obstacle_range_m"] == by[("default", 0)]["obstacle_range_m"]
        assert by[(name, 0)]["avoidable"] == by[("default", 0)]["avoidable"]
    summary = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    safety = summary["safety"]
    assert [r["avoider"] for r in safety["table"]] == ["default", "paper", "threshold", "none"]
    assert [t["id"] for t in safety["targets"]] == list(TARGETS)
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "## Safety (avoidable runs)" in report
    assert "### Targets" in report
    assert sum(1 for r in safety["table"] if r["collision"]["n"]) > 1
    assert (tmp_path / "figures" / "collision_rate_by_avoider.png").is_file()
    assert "(figures/collision_rate_by_avoider.png)" in report
    assert report_markdown(summary, {}).count("## Safety") == 1
