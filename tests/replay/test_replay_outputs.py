"""Replay from files: a bag replays like the log it was exported from, a compact (packed)
run log like the log it was written from up to its quantisation; the summary's keys;
the figures; the settings and overrides; the documented errors."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from replay_fixtures import synthetic_log

from fewbeam import AvoiderConfig
from fewbeam.errors import ConfigError, InputError
from fewbeam.io import LEVEL_STEP_DB, RunLog, export_bag, read_run_log, write_run_log
from fewbeam.replay import (
    ReplaySetting,
    avoider_config,
    config_from_settings_json,
    load_recording,
    parse_sets,
    replay,
    replay_command,
    replay_log,
)
from fewbeam.replay._core import config_json

pytestmark = pytest.mark.tools

ENTRY_KEYS = {
    "label",
    "sensitivity_db",
    "settings",
    "recorded",
    "first_takeover_time_s",
    "first_takeover_range_m",
    "takeover_fraction",
    "takeover_count",
    "false_alarm_count",
    "false_alarm_rate",
    "false_alarm_events_per_min",
    "false_takeover_s_per_min",
    "false_alarm_times_s",
    "command_changes",
    "action_counts",
    "detection",
    "first_detection_time_s",
    "first_detection_range_m",
    "first_map_detection_time_s",
    "first_map_detection_range_m",
    "adaptive_sensitivity",
    "boat_noise_rejection",
    "method",
    "side_switches_before_commit",
    "snapshot_beams",
    "snapshot_vertical_beams",
}


@pytest.fixture(scope="module")
def short_log() -> RunLog:
    """The approach only, from 30 m (the target 30 m ahead, passed at 20 s)."""
    log = synthetic_log(seed=5, duration_s=30.0, noise=False)
    return log


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_a_bag_replays_like_the_log_it_came_from(
    short_log: RunLog, tmp_path: Path, storage: str
) -> None:
    cut = synthetic_log(seed=5, duration_s=8.0)
    bag = export_bag(cut, tmp_path / "bag", storage)  # type: ignore[arg-type]
    from_bag = load_recording(bag)
    settings = [ReplaySetting(4.0), ReplaySetting(10.0, {"boat_noise_rejection": True})]
    a = replay_log(cut, settings)
    b = replay_log(from_bag, settings)
    for ra, rb in zip(a.results, b.results, strict=True):
        assert ra.avoidance.action == rb.avoidance.action
        np.testing.assert_array_equal(ra.avoidance.takeover, rb.avoidance.takeover)
        # Times and navigation pass through integer nanoseconds and a quaternion: the
        # same decisions, risks equal to rounding.
        np.testing.assert_allclose(
            ra.avoidance.collision_probability, rb.avoidance.collision_probability, rtol=1e-9
        )
        np.testing.assert_array_equal(ra.avoidance.health, rb.avoidance.health)


def test_a_compact_log_replays_like_the_log_up_to_its_quantisation(
    short_log: RunLog, tmp_path: Path
) -> None:
    compact = read_run_log(write_run_log(tmp_path / "run.nc", short_log))
    assert short_log.level_db is not None
    quantised = dataclasses.replace(
        short_log, level_db=np.rint(short_log.level_db / LEVEL_STEP_DB) * LEVEL_STEP_DB
    )
    settings = [ReplaySetting(4.0), ReplaySetting(10.0, {"boat_noise_rejection": True})]
    exact = replay_log(short_log, settings)
    from_file = replay_log(compact, settings)
    in_memory = replay_log(quantised, settings)
    for re_, rf, rq in zip(exact.results, from_file.results, in_memory.results, strict=True):
        # The file adds nothing but the stated quantisation: bit for bit as the levels
        # rounded to the step in memory.
        assert rf.avoidance.action == rq.avoidance.action
        np.testing.assert_array_equal(
            rf.avoidance.collision_probability, rq.avoidance.collision_probability
        )
        # Against the unrounded levels (within 1/128 dB): the same commands, takeovers and
        # health on this run; the risks move a little because a sample within half a step
        # of a hard threshold (the detection, the attribution's ranking) can fall on its
        # other side (here by 1e-3 to 4e-3).
        assert rf.avoidance.action == re_.avoidance.action
        np.testing.assert_array_equal(rf.avoidance.takeover, re_.avoidance.takeover)
        np.testing.assert_array_equal(rf.avoidance.health, re_.avoidance.health)
        np.testing.assert_allclose(
            rf.avoidance.collision_probability, re_.avoidance.collision_probability, atol=0.02
        )


def test_replay_writes_the_summary_and_figures(tmp_path: Path) -> None:
    log = synthetic_log(seed=5, duration_s=30.0)
    src = write_run_log(tmp_path / "run.nc", log)
    out = tmp_path / "out"
    summary = replay(src, (4.0, 10.0), ["decision.risk_tolerance=0.2"], out)
    on_disk = json.loads((out / "summary.json").read_text())
    assert on_disk == json.loads(json.dumps(summary))
    assert summary["has_truth"] is True
    assert summary["n_pings"] == log.n_pings
    entries = summary["entries"]
    assert next(e["label"] for e in entries) == "recorded run"
    # The paper's method at each sensitivity, then fewbeam's default as recorded (7 dB).
    assert [e["sensitivity_db"] for e in entries] == [7.0, 4.0, 10.0, 7.0]
    assert [e["method"] for e in entries] == ["recorded", "paper", "paper", "toolkit"]
    assert entries[-1]["label"] == "toolkit default, 7 dB"
    for e in entries:
        assert set(e) >= ENTRY_KEYS
    assert entries[1]["settings"] == {"decision.risk_tolerance": 0.2}
    assert set(entries[1]["detection"]) == set(log.geometry.beam_names)
    assert entries[1]["first_takeover_range_m"] is not None
    expected = {
        "replay_paths.png",
        "replay_echogram.png",
        "replay_echogram_closeup.png",
        "replay_maps.png",
        "polar_map_0.png",
        "polar_map_1.png",
        "polar_map_2.png",
        "replay_detection.png",
    }
    assert set(summary["figures"]) == expected
    for name in expected:
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        assert len(data) > 10_000
    assert not list(out.glob(".*.tmp"))  # written atomically: no temporary left


def test_a_log_without_truth_has_null_truth_metrics(tmp_path: Path) -> None:
    cut = synthetic_log(seed=5, duration_s=25.0)
    bag = export_bag(cut, tmp_path / "bag", "mcap")
    summary = replay(bag, (4.0,), (), tmp_path / "out")
    assert summary["has_truth"] is False
    entry = summary["entries"][-1]
    for key in ("first_takeover_range_m", "false_alarm_rate", "detection"):
        assert entry[key] is None
    assert "replay_detection.png" not in summary["figures"]
    assert "replay_paths.png" in summary["figures"]


def test_replay_command_adds_the_beyond_the_paper_variants(tmp_path: Path) -> None:
    src = write_run_log(tmp_path / "run.nc", synthetic_log(seed=5, duration_s=3.0))
    summary = replay_command(
        src, [4.0, 7.0], [], tmp_path / "out", boat_noise_rejection=True,
        adaptive_sensitivity=True, figures=False,
    )  # fmt: skip
    labels = [e["label"] for e in summary["entries"]]
    assert labels == [
        "recorded run",
        "4 dB",
        "7 dB",
        "4 dB, boat_noise_rejection=true",
        "7 dB, boat_noise_rejection=true",
        "adaptive",
        "toolkit default, 7 dB",
    ]
    # The plain settings without rejection, the variants with it, the adaptive one as
    # the recorded (here: default) settings.
    assert [e["boat_noise_rejection"] for e in summary["entries"][1:]] == [
        False,
        False,
        True,
        True,
        False,  # the paper's method: no rejection
        AvoiderConfig().boat_noise_rejection,
    ]
    assert summary["entries"][-2]["adaptive_sensitivity"] is True


# ------------------------------------------------------------------------ settings
def test_settings_json_round_trips_to_the_config() -> None:
    cfg = AvoiderConfig(boat_noise_rejection=True).replace(
        **{"measurement.sensitivity_db": 4.0, "decision.actions": ("straight", "left", "right")}
    )
    assert config_from_settings_json(config_json(cfg)) == cfg
    # Unknown keys from another producer are ignored; missing ones take the defaults.
    assert config_from_settings_json('{"future_key": 1}') == AvoiderConfig()


def test_overrides_reach_any_depth_and_take_toml_values() -> None:
    sets = parse_sets(["avoider.decision.trajectory_model.turn_rate_std_rps=0.05", "prior=1e-5"])
    cfg = avoider_config(AvoiderConfig(), ReplaySetting(10.0, sets))
    assert cfg.decision.trajectory_model.turn_rate_std_rps == 0.05
    assert cfg.prior == 1e-5
    assert cfg.measurement.sensitivity_db == 10.0


def test_an_unknown_override_names_the_key() -> None:
    with pytest.raises(ConfigError, match=r"decision\.risk_tolerence"):
        avoider_config(AvoiderConfig(), ReplaySetting(4.0, {"decision.risk_tolerence": 0.2}))


def test_an_invalid_override_value_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="prior"):
        avoider_config(AvoiderConfig(), ReplaySetting(4.0, {"prior": 2.0}))


def test_a_negative_sensitivity_is_rejected() -> None:
    with pytest.raises(ConfigError, match="sensitivity_db"):
        ReplaySetting(-1.0)


def test_replay_log_needs_a_setting(short_log: RunLog) -> None:
    with pytest.raises(InputError, match="at least one setting"):
        replay_log(short_log, [])


def test_a_missing_recording_is_an_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such run log or bag"):
        load_recording(tmp_path / "nothing.nc")


def test_the_replay_is_reactive_unless_the_planner_is_kept() -> None:
    """With the planner the recorded mission's guidance is flown again along the recorded
    navigation: the replay at the recorded settings makes the recorded run's decisions
    (to the rounding of the stored levels); without it a⁰ is straight and there is no
    waypoint cost, as in the paper's post-processing."""
    from fewbeam.replay import planner_waypoints
    from fewbeam.scenario import build_run_setup, load_scenario, record_to_run_log, run_closed_loop

    sc = load_scenario("head_on_sphere", overrides={"scenario.duration_s": 40.0})
    record = run_closed_loop(build_run_setup(sc))
    log = record_to_run_log(record, created_utc="2026-01-01T00:00:00+00:00")
    assert log.avoidance is not None
    waypoints = planner_waypoints(log)
    assert len(waypoints) == log.n_pings
    first = waypoints[0]
    assert first is not None
    assert first.track_heading_rad == pytest.approx(0.0, abs=1e-9)  # the line runs north
    assert first.cross_track_m == pytest.approx(0.0, abs=1e-6)
    recorded = log.avoidance
    kept = replay_log(log, [ReplaySetting(None)], planner=True).results[0].avoidance
    reactive = replay_log(log, [ReplaySetting(None)]).results[0].avoidance
    same = np.mean([a == b for a, b in zip(kept.action, recorded.action, strict=True)])
    assert same > 0.95
    assert abs(int(kept.takeover.sum()) - int(recorded.takeover.sum())) <= 0.05 * int(
        recorded.takeover.sum()
    )
    assert int(reactive.takeover.sum()) < int(recorded.takeover.sum())


def test_the_planner_needs_the_logs_mission(short_log: RunLog, tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"no \[mission\] table"):
        replay_log(short_log, [ReplaySetting(7.0)], planner=True)
    path = write_run_log(tmp_path / "run.nc", short_log)
    summary = replay(path, [7.0], out_dir=tmp_path / "out", figures=False)
    assert summary["planner"] is False


def test_the_summary_lists_the_beams_holding_the_target_at_the_snapshot(tmp_path: Path) -> None:
    """The paper's 21 m table, per setting: the beams whose cells hold the target then."""
    log = synthetic_log(seed=5, duration_s=30.0)
    src = write_run_log(tmp_path / "run.nc", log)
    summary = replay(src, (4.0, 10.0), [], tmp_path / "out", figures=False)
    assert summary["snapshot_target_range_m"] is not None
    assert summary["snapshot_target_range_m"] == pytest.approx(21.0, abs=0.5)
    entries = summary["entries"]
    assert entries[0]["label"] == "recorded run"
    assert entries[0]["snapshot_beams"] is None
    names = set(log.geometry.beam_names)
    for e in entries[1:]:
        assert set(e["snapshot_beams"]) <= names
    # The lower threshold holds the target in at least as many beams.
    assert set(entries[1]["snapshot_beams"]) >= set(entries[2]["snapshot_beams"])
    # The paper's figure is the horizontal slice: the table keeps its beams, the vertical
    # slice's are listed beside it.
    horizontal = {log.geometry.beam_names[b] for b in log.geometry.horizontal_fan_indices}
    for e in entries[1:]:
        assert set(e["snapshot_beams"]) <= horizontal
        assert set(e["snapshot_vertical_beams"]) <= (names - horizontal) | {"C"}
    table = summary["paper_comparison"]
    assert list(table["settings"]) == ["4 dB", "10 dB"]
    for row in table["settings"].values():
        assert row["snapshot_as_paper"] in (True, False)
    for key in ("first_detection_strictly_ordered", "false_alarm_strictly_ordered"):
        assert table[key] in (True, False, None)


def test_the_paper_method_keeps_the_sonars_blanking() -> None:
    """The replay's paper method changes the decision rule, not the sonar's blanking range;
    ``AvoiderConfig.paper()`` (fewbeam before issue 12) also drops the blanking."""
    base = AvoiderConfig()
    cfg = avoider_config(base, ReplaySetting(7.0, method="paper"))
    assert cfg.measurement.attribution == "per_beam"
    assert cfg.decision.a0 == "hold_heading"
    assert cfg.boat_noise_rejection is False
    assert cfg.decision.blanking_m == base.decision.blanking_m
    assert AvoiderConfig.paper().decision.blanking_m == 0.0
    # An override still wins over the method.
    assert avoider_config(
        base, ReplaySetting(7.0, {"boat_noise_rejection": True}, method="paper")
    ).boat_noise_rejection


def test_an_unknown_method_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="method"):
        ReplaySetting(7.0, method="bogus")  # type: ignore[arg-type]


def test_side_switches_count_reversals_up_to_the_closest_approach() -> None:
    from fewbeam.replay._metrics import decision_metrics

    acts = ["straight", "right", "straight", "left", "up", "left", "right", "left", "left"]
    tk = np.array([0, 1, 0, 1, 1, 1, 1, 1, 1], dtype=bool)
    ahead = np.array([1, 1, 1, 1, 1, 1, 1, 1, 0], dtype=bool)
    # Closest approach at ping 6: right, left, (up), left, right -> 2 reversals.
    clearance = np.array([9.0, 8.0, 7.0, 6.0, 5.0, 4.0, 3.0, 3.5, 4.0])
    m = decision_metrics(
        np.arange(9) * 0.1, 0.1, acts, tk, action_names=["straight", "left", "right", "up"],
        any_in_corridor=ahead, clearance_m=clearance,
    )  # fmt: skip
    assert m["side_switches_before_commit"] == 2
    none = decision_metrics(
        np.arange(9) * 0.1, 0.1, ["straight"] * 9, np.zeros(9, dtype=bool),
        action_names=["straight"], any_in_corridor=ahead, clearance_m=clearance,
    )  # fmt: skip
    assert none["side_switches_before_commit"] is None


def test_the_paper_table_checks_the_orderings() -> None:
    from fewbeam.replay import paper_comparison

    def entry(d: float, t: float, f: float, beams: list[str]) -> dict[str, object]:
        return {"method": "paper", "settings": {}, "sensitivity_db": d,
                "first_detection_time_s": t, "false_alarm_rate": f,
                "side_switches_before_commit": 1, "snapshot_beams": beams}  # fmt: skip

    tie = paper_comparison(
        [entry(4.0, 1.0, 0.3, ["C", "H+1"]), entry(7.0, 1.0, 0.2, ["C"]), entry(10.0, 2.0, 0.1, [])]
    )
    assert tie is not None
    assert tie["first_detection_strictly_ordered"] is False
    assert tie["false_alarm_strictly_ordered"] is True
    assert tie["snapshot_as_paper"] is True
    both_sides = paper_comparison([entry(4.0, 1.0, 0.3, ["H-1", "C", "H+1"])])
    assert both_sides is not None
    assert both_sides["settings"]["4 dB"]["snapshot_as_paper"] is False
    assert paper_comparison([{"method": "toolkit", "settings": {}, "sensitivity_db": 4.0}]) is None
