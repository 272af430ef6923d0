"""The field trial as the paper reports it (issue 13's acceptance), end to end.

``fewbeam demo`` re-enacts the Claytor Lake trial at the paper's low sensitivity and
``fewbeam replay --sensitivity 4,7,10`` post-processes it with the paper's method: the
first detections are strictly ordered 4 < 7 < 10 dB, the false alarms the other way,
and at the 21 m moment the beams holding the float are the paper's (none / C / C and an
adjacent beam). One closed-loop run of the whole scenario and four replays of it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from fewbeam.replay import replay
from fewbeam.scenario import load_scenario, run_scenario

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def trial(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], dict[str, Any], Path]:
    out = tmp_path_factory.mktemp("claytor")
    run = run_scenario(load_scenario("claytor"), out)
    summary = replay(out / "run.nc", (4.0, 7.0, 10.0), (), out / "replay")
    return run, summary, out / "replay"


def test_the_demo_avoids_the_float_and_completes_its_mission(trial: Any) -> None:
    run, _, _ = trial
    assert run["collided"] is False
    assert run["mission_completed"] is True


def test_the_replay_orders_the_sensitivities_as_the_paper(trial: Any) -> None:
    _, summary, _ = trial
    table = summary["paper_comparison"]
    rows = table["settings"]
    assert list(rows) == ["4 dB", "7 dB", "10 dB"]
    first = [rows[k]["first_detection_time_s"] for k in rows]
    false = [rows[k]["false_alarm_rate"] for k in rows]
    assert first[0] < first[1] < first[2]
    assert false[0] > false[1] > false[2]
    assert table["first_detection_strictly_ordered"] is True
    assert table["false_alarm_strictly_ordered"] is True


def test_the_21_m_map_is_the_papers(trial: Any) -> None:
    _, summary, _ = trial
    assert summary["snapshot_target_range_m"] == pytest.approx(21.0, abs=0.3)
    rows = summary["paper_comparison"]["settings"]
    assert rows["10 dB"]["snapshot_beams"] == []
    assert rows["7 dB"]["snapshot_beams"] == ["C"]
    four = set(rows["4 dB"]["snapshot_beams"])
    assert "C" in four
    assert len(four - {"C"}) == 1
    assert four - {"C"} <= {"H-1", "H+1"}
    assert summary["paper_comparison"]["snapshot_as_paper"] is True


def test_the_toolkit_default_is_shown_beside_the_paper(trial: Any) -> None:
    _, summary, _ = trial
    methods = [e["method"] for e in summary["entries"]]
    assert methods == ["recorded", "paper", "paper", "paper", "toolkit"]
    assert summary["entries"][-1]["label"] == "toolkit default, 10 dB"


def test_the_papers_figures_are_written(trial: Any) -> None:
    _, summary, out = trial
    for name in ("replay_echogram.png", "replay_echogram_closeup.png", "replay_maps.png"):
        assert name in summary["figures"]
        assert (out / name).stat().st_size > 10_000
