"""The paper's post-processed sensitivity study on a seeded synthetic run, and boat-noise
rejection and adaptive sensitivity beside it."""

from __future__ import annotations

import numpy as np
import pytest
from replay_fixtures import NOISE_BEAMS, NOISE_PASSES, synthetic_log

from fewbeam import AvoiderConfig
from fewbeam.measurement._adaptive import sensitivity_for_rate
from fewbeam.replay import ReplayResult, ReplaySetting, replay_log

pytestmark = pytest.mark.tools

SETTINGS = (
    ReplaySetting(4.0),
    ReplaySetting(7.0),
    ReplaySetting(10.0),
    ReplaySetting(4.0, {"boat_noise_rejection": True}),
    ReplaySetting(None, {"adaptive_sensitivity": True}),
)


@pytest.fixture(scope="module")
def result() -> ReplayResult:
    # The paper's post-processed study: its avoider (per-beam evidence, no boat-noise
    # rejection unless a setting asks for it).
    return replay_log(synthetic_log(seed=1), SETTINGS, base_config=AvoiderConfig.paper())


def _m(result: ReplayResult, k: int, key: str) -> float:
    value = result.results[k].metrics[key]
    assert value is not None, (k, key)
    return float(value)


def test_high_sensitivity_takes_over_first_at_the_greatest_range(result: ReplayResult) -> None:
    t = [_m(result, k, "first_detection_time_s") for k in range(3)]
    r = [_m(result, k, "first_detection_range_m") for k in range(3)]
    assert t[0] < t[1] < t[2]
    assert r[0] > r[1] > r[2]
    # Each first detection is a ping under takeover with the target in the corridor.
    assert result.truth is not None
    for k in range(3):
        i = int(np.argmin(np.abs(result.log.ping_time_s - t[k])))
        assert result.results[k].avoidance.takeover[i]
        assert result.truth.in_corridor[i]


def test_high_sensitivity_has_the_most_false_alarms(result: ReplayResult) -> None:
    fa = [_m(result, k, "false_alarm_rate") for k in range(3)]
    assert fa[0] > fa[1] >= fa[2]
    assert fa[0] > fa[2]
    # The rate is the time under a false takeover per minute, beside the event count.
    for k in range(3):
        m = result.results[k].metrics
        assert m["false_alarm_rate"] == m["false_takeover_s_per_min"]
        assert (m["false_alarm_count"] > 0) == (m["false_takeover_s_per_min"] > 0)
    # The false alarms are the boat noise's: during or just after a boat's pass.
    for k in range(3):
        for t in result.results[k].metrics["false_alarm_times_s"]:
            assert any(s <= t <= e + 2.0 for s, e, _ in NOISE_PASSES), t


def test_detection_range_of_the_centre_beam_falls_with_sensitivity(result: ReplayResult) -> None:
    det = [result.results[k].metrics["detection"]["C"]["range_m"] for k in range(3)]
    assert None not in det
    assert det[0] > det[1] > det[2]


def test_boat_noise_rejection_cuts_false_alarms_without_delaying_detection(
    result: ReplayResult,
) -> None:
    plain, rejecting = result.results[0], result.results[3]
    assert _m(result, 3, "false_alarm_rate") < _m(result, 0, "false_alarm_rate")
    assert _m(result, 3, "first_detection_time_s") <= _m(result, 0, "first_detection_time_s")
    assert (
        rejecting.metrics["detection"]["C"]["range_m"] >= plain.metrics["detection"]["C"]["range_m"]
    )
    # Only the port beams, only while a boat passes, are left out.
    g = result.log.geometry
    rows = {g.beam_index(b) for b in NOISE_BEAMS}
    pings, beams = np.nonzero(rejecting.noisy_beams)
    assert pings.size > 0
    assert set(beams.tolist()) <= rows
    t = result.log.ping_time_s[pings]
    assert all(any(s <= x <= e for s, e, _ in NOISE_PASSES) for x in t)
    assert not plain.noisy_beams.any()


def test_adaptive_sensitivity_raises_delta_in_the_noisy_beams_only(result: ReplayResult) -> None:
    adaptive = result.results[4]
    g = result.log.geometry
    sens = adaptive.sensitivity_db
    quiet = result.log.ping_time_s < NOISE_PASSES[0][0]
    expected = float(sensitivity_for_rate(5e-3, 10))  # 6.9 dB on a Rayleigh background
    assert np.all(np.abs(np.median(sens[quiet][30:], axis=0) - expected) < 0.5)
    assert np.all(np.abs(sens[quiet][30:] - expected) < 1.5)
    peak = np.argmin(np.abs(result.log.ping_time_s - 0.5 * sum(NOISE_PASSES[2][:2])))
    port, centre = g.beam_index("H-1"), g.beam_index("C")
    assert sens[peak, port] > sens[peak, centre] + 3.0
    assert _m(result, 4, "false_alarm_rate") < _m(result, 0, "false_alarm_rate")


def test_the_snapshot_is_taken_21_m_from_the_target(result: ReplayResult) -> None:
    assert result.truth is not None
    assert result.snapshot_index is not None
    assert result.truth.target_range_m[result.snapshot_index] == pytest.approx(21.0, abs=0.2)
    for r in result.results:
        assert r.snapshot is not None
        assert set(r.snapshot) == {"horizontal", "vertical"}


def test_recorded_run_is_scored_too(result: ReplayResult) -> None:
    rec = result.recorded_metrics
    assert rec is not None
    assert rec["recorded"] is True
    assert rec["takeover_fraction"] == 0.0
    assert rec["sensitivity_db"] == 7.0


def test_replay_is_deterministic() -> None:
    log = synthetic_log(seed=2, duration_s=6.0)
    a = replay_log(log, [ReplaySetting(4.0)]).results[0].avoidance
    b = replay_log(log, [ReplaySetting(4.0)]).results[0].avoidance
    np.testing.assert_array_equal(a.collision_probability, b.collision_probability)
    assert a.action == b.action
