"""Closed-loop avoidance behaviours of issue 12, each on one seeded encounter.

Every run is the real closed loop: the physical simulator (cross-beam correlated fading),
the avoider at its defaults, the helm and the vehicle model. What the behaviours gain over
the paper's avoider over many encounters is the ``safety`` campaign's job
(``docs/campaigns.md``).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
import pytest

from fewbeam.scenario import RunRecord, build_run_setup, load_scenario, run_closed_loop
from fewbeam.scenario import run_metrics as metrics_of

pytestmark = pytest.mark.tools


@functools.cache
def _run(name: str, overrides: tuple[tuple[str, Any], ...] = ()) -> RunRecord:
    sc = load_scenario(name, overrides=dict(overrides))
    return run_closed_loop(build_run_setup(sc))


def _left_right_reversals(record: RunRecord) -> int:
    """Switches between left and right while the avoider holds control, per takeover."""
    worst = 0
    side: str | None = None
    count = 0
    for d in record.decisions:
        if not d.takeover:
            side, count = None, 0
            continue
        if d.action in ("left", "right"):
            if side is not None and d.action != side:
                count += 1
                worst = max(worst, count)
            side = d.action
    return worst


def test_bright_sphere_dead_ahead_leaves_the_sides_free_and_turns() -> None:
    """A 1.3 m sphere (TS about -10 dB) dead ahead: at the takeover the turns are safe."""
    over = (("targets[0].radius_m", 0.63),)
    record = _run("head_on_sphere", over)
    first = next(d for d in record.decisions if d.takeover)
    tol = 0.1
    assert first.collision_probability["left"] < tol
    assert first.collision_probability["right"] < tol
    turns = {d.action for d in record.decisions if d.takeover} & {"left", "right", "up", "down"}
    assert turns
    m = metrics_of(record)
    assert not m["collided"]
    assert m["mission_completed"]


def test_two_pilings_straddling_the_track_are_passed_without_contact() -> None:
    record = _run("pilings")
    m = metrics_of(record)
    assert not m["collided"]
    assert m["min_clearance_m"] > 0.5
    assert m["mission_completed"]


def test_control_is_released_only_when_the_way_back_is_clear() -> None:
    """At every release the helm's own plan back to its line carried no risk."""
    record = _run("head_on_sphere")
    releases = [
        d
        for prev, d in zip(record.decisions, record.decisions[1:], strict=False)
        if prev.takeover and not d.takeover
    ]
    assert releases
    assert all(d.plan_collision_probability <= 0.1 * 0.3 + 1e-12 for d in releases)
    # After each release the vehicle stays clear of the sphere.
    assert float(np.min(record.target_clearance_m)) > 1.0


def test_at_most_one_side_reversal_on_head_on_sphere() -> None:
    record = _run("head_on_sphere")
    assert _left_right_reversals(record) <= 1
    assert max(d.side_reversals for d in record.decisions) <= 1


def test_remus100_at_2_mps_ends_without_collision() -> None:
    record = _run("remus_sphere")
    m = metrics_of(record)
    assert not m["collided"]
    assert m["min_clearance_m"] > 0.5
    assert m["mission_completed"]


def test_angled_wall_is_rounded_at_its_free_end() -> None:
    """A wall across the fan at 75° to the track, two fish at the port turn's start, 2 m/s."""
    record = _run("angled_wall")
    m = metrics_of(record)
    assert not m["collided"]
    assert m["min_clearance_m"] > 0.5
