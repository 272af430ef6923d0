"""The closed loop end to end on a shipped scenario (vehicle → sonar → avoider → autopilot)."""

from __future__ import annotations

import json
from typing import Any

import pytest

from fewbeam.scenario import (
    build_run_setup,
    load_scenario,
    run_closed_loop,
    run_metrics,
    run_scenario,
)

pytestmark = pytest.mark.tools


def _metrics(**overrides: Any) -> dict[str, Any]:
    sc = load_scenario("head_on_sphere", overrides=overrides)
    return run_metrics(run_closed_loop(build_run_setup(sc)))


@pytest.fixture(scope="module")
def default_run() -> dict[str, Any]:
    return _metrics()


def test_head_on_sphere_is_avoided_early_and_the_mission_completed(
    default_run: dict[str, Any],
) -> None:
    m = default_run
    assert not m["collided"]
    assert m["first_takeover_range_m"] is not None
    assert m["first_takeover_range_m"] > 10.0
    assert m["mission_completed"]
    assert m["min_clearance_m"] > 0.5
    assert m["path_deviation_max_m"] < 25.0


def test_same_scenario_and_seed_give_identical_summary(tmp_path: Any) -> None:
    sc = load_scenario("head_on_sphere", overrides={"scenario.duration_s": 20.0})
    a = run_scenario(sc, tmp_path / "a", created_utc="2026-01-01T00:00:00+00:00")
    b = run_scenario(sc, tmp_path / "b", created_utc="2026-01-01T00:00:00+00:00")
    assert (tmp_path / "a" / "summary.json").read_bytes() == (
        tmp_path / "b" / "summary.json"
    ).read_bytes()
    assert json.loads((tmp_path / "a" / "summary.json").read_text())["n_pings"] == a["n_pings"]
    assert a == b
