"""The RunLog data model: construction checks and helpers."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from io_fixtures import ACTIONS, make_log

from fewbeam.errors import InputError
from fewbeam.io import Avoidance, Navigation, Provenance, RawCounts, RunLog, Truth

pytestmark = pytest.mark.tools


def test_level_shape_error_names_field_and_shapes() -> None:
    log = make_log()
    with pytest.raises(
        InputError, match=r"RunLog.level_db: expected shape .* = \(20, 9, 219\), got \(20, 9, 218\)"
    ):
        dataclasses.replace(log, level_db=np.zeros((20, 9, 218)))


def test_needs_pings() -> None:
    log = make_log()
    with pytest.raises(InputError, match="give level_db or counts"):
        dataclasses.replace(log, level_db=None)


def test_counts_shape_checked() -> None:
    log = make_log()
    raw = RawCounts(np.zeros((20, 9, 10), dtype=np.uint8))
    with pytest.raises(InputError, match=r"RunLog.counts.counts: expected shape"):
        dataclasses.replace(log, counts=raw)


def test_counts_dtype_checked() -> None:
    with pytest.raises(InputError, match="integer dtype"):
        RawCounts(np.zeros((1, 1, 1)))


def test_avoidance_ping_count_checked() -> None:
    log = make_log()
    av = log.avoidance
    assert av is not None
    short = Avoidance(
        ACTIONS,
        av.action[:5],
        av.takeover[:5],
        av.best_action[:5],
        av.collision_probability[:5],
        av.expected_loss[:5],
        av.health[:5],
        av.health_flag_names,
        av.settings_json,
    )
    with pytest.raises(InputError, match=r"RunLog.avoidance: expected 20 pings"):
        dataclasses.replace(log, avoidance=short)


def test_avoidance_unknown_action() -> None:
    with pytest.raises(InputError, match="'jump', not among the action names"):
        Avoidance(("straight",), ("jump",), [False], ("straight",), [[0.0]], [[0.0]], [0])


def test_avoidance_probability_range() -> None:
    with pytest.raises(InputError, match=r"collision_probability must lie in \[0, 1\]"):
        Avoidance(("straight",), ("straight",), [False], ("straight",), [[1.5]], [[0.0]], [0])


def test_avoidance_health_bits_named() -> None:
    with pytest.raises(InputError, match="sets bits beyond the 1 named"):
        Avoidance(("a",), ("a",), [False], ("a",), [[0.0]], [[0.0]], [2], ("x",))


def test_truth_shapes() -> None:
    with pytest.raises(InputError, match=r"Truth.target_position_ned_m: expected shape"):
        Truth(("a",), ("sphere",), np.zeros((2, 2, 3)), [1.0, 2.0], [[1.0], [2.0]])


def test_navigation_time_must_not_go_back() -> None:
    with pytest.raises(InputError, match="goes back at index 2"):
        Navigation([0.0, 1.0, 0.5])


def test_provenance_iso_time() -> None:
    with pytest.raises(InputError, match="ISO 8601"):
        Provenance("0.1.0", "x", "yesterday")


def test_provenance_json() -> None:
    with pytest.raises(InputError, match="not valid JSON"):
        Provenance("0.1.0", "x", "2025-01-01T00:00:00", configuration_json="{")


def test_nearest_navigation_index() -> None:
    nav = Navigation([0.0, 1.0, 2.0])
    assert nav.nearest_index([-1.0, 0.4, 0.5, 0.6, 5.0]).tolist() == [0, 0, 0, 1, 2]


def test_counts_to_level() -> None:
    raw = RawCounts(np.array([[[10, 20]]], dtype=np.uint16), 0.5, 100.0, 20.0, 0.01)
    r = np.array([1.0, 10.0])
    expected = np.array([10, 20]) * 0.5 + 100.0 - (20 * np.log10(r) + 0.02 * r)
    np.testing.assert_allclose(raw.to_level_db(r)[0, 0], expected)


def test_arrays_are_read_only() -> None:
    log = make_log()
    assert log.level_db is not None
    with pytest.raises(ValueError, match="read-only"):
        log.level_db[0, 0, 0] = 1.0


def test_ping_and_levels() -> None:
    log = make_log(counts=True)
    only_counts = dataclasses.replace(log, level_db=None)
    assert only_counts.ping(0).level_db.shape == (9, 219)
    assert isinstance(RunLog, type)
