"""Running campaigns: the analytic toy through the closed loop, serial == Dask, error rows."""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq
import pytest
from campaign_helpers import FailOn, rows_without_wall_time, toy_campaign, toy_run, toy_table

from fewbeam.campaign import (
    SCHEMA,
    campaign_from_dict,
    read_results,
    run_campaign,
    run_one,
    wilson_interval,
)
from fewbeam.errors import CampaignError, ConfigError, InputError
from fewbeam.plots import campaign_figures

pytestmark = pytest.mark.tools


@pytest.fixture(scope="module")
def toy_serial(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The analytic toy campaign (avoidance off), serially through the real closed loop."""
    out = tmp_path_factory.mktemp("toy") / "serial"
    result = run_campaign(toy_campaign(n_enc=10), out, workers=0, figures=campaign_figures)
    assert result.complete
    assert result.n_errors == 0
    return out


def test_toy_collision_rate_is_the_on_track_share(toy_serial: Path) -> None:
    """Avoidance off: a run collides exactly when its obstacle is on the track.

    Obstacles are on the track with probability 0.5, so the number of collisions is
    Binomial(n, 0.5); 0.5 must lie in the observed Wilson 95 % interval, and every run must
    match the geometry (on the track: clearance of the straight path ≤ 0).
    """
    rows = read_results(toy_serial).to_pylist()
    assert len(rows) == 20
    for r in rows:
        assert r["status"] == "ok", r["error"]
        assert r["collided"] == r["obstacle_on_track"] == (r["straight_path_clearance_m"] <= 0)
        assert r["collided_with_obstacle"] == r["collided"]
        assert r["obstacle_clearance_m"] == pytest.approx(r["straight_path_clearance_m"], abs=0.02)
        assert not r["unnecessary_manoeuvre"]
        assert r["mission_completed"]
    k = sum(r["collided"] for r in rows)
    lo, hi = wilson_interval(k, len(rows))
    assert lo <= 0.5 <= hi


def test_serial_and_two_workers_write_identical_rows(toy_serial: Path, tmp_path: Path) -> None:
    out = tmp_path / "dask"
    result = run_campaign(toy_campaign(n_enc=10), out, workers=2)
    assert result.complete
    assert result.n_workers == 2
    assert rows_without_wall_time(read_results(out)) == rows_without_wall_time(
        read_results(toy_serial)
    )


def test_outputs_are_written(toy_serial: Path) -> None:
    for name in ("results.parquet", "summary.json", "report.md", "campaign.json"):
        assert (toy_serial / name).is_file()
    assert not list((toy_serial / "runs").glob("*.parquet"))  # compacted
    figures = sorted(p.name for p in (toy_serial / "figures").glob("*.png"))
    assert figures == ["clearance.png", "collision_rate.png", "detection_range.png", "tradeoff.png"]
    report = (toy_serial / "report.md").read_text(encoding="utf-8")
    assert "![Collision rate per beam layout" in report
    assert "figures/tradeoff.png" in report
    assert pq.read_schema(toy_serial / "results.parquet").names == SCHEMA.names


def test_run_one_reproduces_a_row_alone(toy_serial: Path) -> None:
    rows = {r["run_id"]: r for r in read_results(toy_serial).to_pylist()}
    alone = run_one(toy_campaign(n_enc=10), "c0001-e000007")
    stored = rows["c0001-e000007"]
    for key in ("wall_time_s", "cpu_time_s"):
        alone.pop(key), stored.pop(key)
    assert alone == stored


def test_a_run_that_raises_is_an_error_row(tmp_path: Path) -> None:
    c = toy_campaign(n_enc=5)
    result = run_campaign(c, tmp_path, workers=0, run_function=FailOn((1, 3)))
    assert result.complete
    assert result.n_errors == 4
    assert result.n_ran == 10
    rows = read_results(tmp_path).to_pylist()
    bad = [r for r in rows if r["status"] == "error"]
    assert sorted(r["encounter"] for r in bad) == [1, 1, 3, 3]
    for r in bad:
        assert "ValueError: injected failure at encounter" in r["error"]
        assert r["run_seed"] > 0
        assert r["collided"] is None
    summary = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "## Errors" in summary


def test_rerun_does_nothing_and_only_reruns_chosen_runs(tmp_path: Path) -> None:
    c = toy_campaign(n_enc=4)
    run_campaign(c, tmp_path, workers=0, run_function=toy_run, analyse=False)
    again = run_campaign(c, tmp_path, workers=0, run_function=toy_run, analyse=False)
    assert again.n_ran == 0
    assert again.n_skipped == 8
    assert again.complete
    only = run_campaign(
        c, tmp_path, workers=0, run_function=toy_run, only=["c0001-e000002"], analyse=False
    )
    assert only.n_ran == 1
    ids = read_results(tmp_path).column("run_id").to_pylist()
    assert len(ids) == len(set(ids)) == 8


def test_another_campaign_in_the_folder_is_refused(tmp_path: Path) -> None:
    run_campaign(toy_campaign(n_enc=2), tmp_path, workers=0, run_function=toy_run, analyse=False)
    with pytest.raises(CampaignError, match="holds results of another campaign"):
        run_campaign(
            toy_campaign(n_enc=3), tmp_path, workers=0, run_function=toy_run, analyse=False
        )


def test_a_setting_no_run_can_use_is_a_config_error(tmp_path: Path) -> None:
    t = toy_table(n_enc=2)
    t["avoider"]["horizon_s"] = 30.0
    with pytest.raises(ConfigError, match=r"cell 0 \(layout=single\): no run can start: .*horizon"):
        run_campaign(campaign_from_dict(t, "toy.toml"), tmp_path, workers=0)
    assert not list((tmp_path / "runs").glob("*.parquet"))


def test_workers_and_scheduler_together_are_refused(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="one or the other"):
        run_campaign(toy_campaign(), tmp_path, workers=2, scheduler="tcp://127.0.0.1:1")


def test_rich_progress_draws_runs_failures_and_eta(tmp_path: Path) -> None:
    import io

    from rich.console import Console

    from fewbeam.campaign import rich_progress

    buffer = io.StringIO()
    console = Console(file=buffer, width=120, force_terminal=False)
    with rich_progress(console, description="toy") as progress:
        run_campaign(
            toy_campaign(n_enc=3), tmp_path, workers=0, run_function=FailOn((1,)),
            progress=progress, analyse=False,
        )  # fmt: skip
    text = buffer.getvalue()
    assert "toy" in text
    assert "6/6" in text
    assert "failed 2" in text
    assert "ETA" in text
