"""The benchmark suite runs in-process (tiny mode) and writes every key; no timed assertions."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fewbeam.bench import BenchmarkCheckError, BenchReport, check, format_table, run_benchmarks

KEYS = {
    "mode",
    "machine",
    "checks",
    "avoider_step_us",
    "avoider_parts_us",
    "oracle_speedup",
    "simulate_ping_us",
    "closed_loop",
    "closed_loop_realtime_factor",
    "scaling",
    "import_s",
    "ros2_latency",
    "live_loop_latency",
    "goals",
    "elapsed_s",
}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> tuple[BenchReport, Path]:
    path = tmp_path_factory.mktemp("bench") / "out.json"
    seen: list[str] = []
    report = run_benchmarks(json_path=path, progress=seen.append, tiny=True)
    assert seen, "progress was never called"
    return report, path


def test_tiny_run_writes_every_key(tiny: tuple[BenchReport, Path]) -> None:
    report, path = tiny
    data = json.loads(path.read_text())
    assert set(data) == KEYS
    assert data == json.loads(report.to_json())
    for rep in ("2x2d", "3d"):
        step = data["avoider_step_us"][rep]
        assert {"p50", "p99", "max", "realtime_margin"} <= set(step)
        assert step["p50"] <= step["p99"] <= step["max"]
        for part in ("propagation", "measurement_update", "decision"):
            assert {"p50", "p99"} <= set(data["avoider_parts_us"][rep][part])
        assert data["checks"][f"scripted_approach_{rep}"]["first_takeover_range_m"] > 10.0
    assert {"p50", "p99"} <= set(data["simulate_ping_us"])
    ros = data["ros2_latency"]
    if "skipped" not in ros:
        assert ros["n_pings"] == 5
        assert ros["latency_ms"]["p50"] <= ros["latency_ms"]["p99"] <= ros["latency_ms"]["max"]
        assert {"ping_in_ms", "step_ms", "decision_out_ms", "ping_interval_ms"} <= set(ros)
    live = data["live_loop_latency"]
    if "skipped" not in live:
        assert live["n_pings"] == 5
        assert live["lost"] == 0
        assert live["latency_ms"]["p50"] <= live["latency_ms"]["p99"] <= live["latency_ms"]["max"]
    assert data["closed_loop_realtime_factor"] > 0
    assert not data["closed_loop"]["collided"]
    for series in ("bins", "beams"):
        assert len(data["scaling"][series]["cases"]) == 3
        assert isinstance(data["scaling"][series]["exponent_2x2d"], float)
    assert set(data["scaling"]["beams"]["cases"]) == {"9", "33", "128"}
    assert data["import_s"]["onboard_core"] > 0
    machine = data["machine"]
    assert {"cpu_model", "logical_cores", "python", "numpy", "scipy", "blas"} <= set(machine)
    assert {g["key"] for g in data["goals"]} >= {
        "avoider_step_us.2x2d.p50",
        "import_s.onboard_core",
    }


def test_the_table_names_every_section(tiny: tuple[BenchReport, Path]) -> None:
    report, _ = tiny
    table = format_table(report)
    assert table == str(report)
    for word in (
        "Avoider.step",
        "propagation",
        "simulate_ping",
        "closed loop",
        "scaling",
        "import",
        "goals",
    ):
        assert word in table
    assert "[" not in table  # printed through rich: no markup brackets


def test_a_failed_check_raises() -> None:
    with pytest.raises(BenchmarkCheckError, match="benchmark check failed: the answer"):
        check(False, "the answer")
