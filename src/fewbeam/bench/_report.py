"""The benchmark's report: its JSON document, and the table a person reads."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["BenchReport", "format_table"]


@dataclass(frozen=True, eq=False)
class BenchReport:
    """The benchmark's results: ``results`` is the JSON document (plain values).

    ``str(report)`` is the table of :func:`format_table`.
    """

    results: Mapping[str, Any]

    def __str__(self) -> str:
        return format_table(self)

    def to_json(self) -> str:
        """The results as indented JSON text."""
        return json.dumps(self.results, indent=2, sort_keys=False)


def format_table(report: BenchReport) -> str:
    """The report as a plain-text table (µs unless stated; p50 / p99 / max)."""
    r = report.results
    lines = _header(r["mode"], r["machine"])
    lines += _step_rows(r["avoider_step_us"], r["avoider_parts_us"])
    lines.append(_row("simulate_ping, field-trial world (us)", r["simulate_ping_us"]))
    lines += _latency_rows(
        r.get("ros2_latency", {}), "ROS 2 ping in -> decision out, loopback (ms)", "ROS 2 latency"
    )
    lines += _latency_rows(
        r.get("live_loop_latency", {}),
        "fewbeam live loop, ROS 2 in -> out (ms)",
        "fewbeam live loop latency",
    )
    lines.append(_closed_loop_line(r["closed_loop"]))
    lines += _scaling_rows(r["scaling"])
    lines += _import_rows(r["import_s"])
    lines += _speedup_rows(r["oracle_speedup"])
    lines += _goal_rows(r["goals"])
    lines.append(f"(all checks passed; {r['elapsed_s']:.0f} s)")
    return "\n".join(lines)


def _fmt(x: object, nd: int = 0) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:,.{nd}f}"
    return str(x)


def _row(name: str, s: Mapping[str, Any]) -> str:
    """A case's p50 / p99 / max."""
    return f"{name:44s} {_fmt(s['p50']):>9s} {_fmt(s['p99']):>9s} {_fmt(s['max']):>9s}"


def _header(mode: str, m: Mapping[str, Any]) -> list[str]:
    return [
        f"fewbeam bench ({mode}): {m['cpu_model']}, {m['usable_cores']} core(s), "
        f"load {m['load_average_1_5_15'][0]}; Python {m['python']}, numpy {m['numpy']}, "
        f"scipy {m['scipy']}",
        "",
        f"{'case':44s} {'p50':>9s} {'p99':>9s} {'max':>9s}",
    ]


def _step_rows(steps: Mapping[str, Any], parts: Mapping[str, Any]) -> list[str]:
    """Per map representation: the step, its margin, CPU-time figures and parts."""
    lines = []
    for rep, s in steps.items():
        lines.append(_row(f"Avoider.step prototype {rep} (us)", s))
        lines.append(f"{'  real-time margin (interval / p99)':44s} {s['realtime_margin']:>9.0f}x")
        lines.append(
            f"{'  CPU-time mean; best mean of 10 steps':44s} {_fmt(s['process_time_mean']):>9s} "
            f"{_fmt(s['min_chunk_mean']):>9s}"
        )
        for part in ("propagation", "measurement_update", "decision"):
            lines.append(_row(f"  {part.replace('_', ' ')}", parts[rep][part]))
        miss = parts[rep].get("cache_miss_ms")
        if miss:
            lines.append(
                f"  cache miss: translation operators {miss['translation_operators']:.1f} ms, "
                f"swept-cell operator {miss['swept_cell_operator']:.1f} ms"
            )
    return lines


def _latency_rows(case: Mapping[str, Any], label: str, name: str) -> list[str]:
    """A ROS 2 latency case (ms) and its margin; a line if it was skipped; none if absent."""
    if "latency_ms" in case:
        ms = case["latency_ms"]
        return [
            f"{label:44s} {ms['p50']:>9.2f} {ms['p99']:>9.2f} {ms['max']:>9.2f}",
            f"{'  ping interval (ms); interval / p99':44s} {case['ping_interval_ms']:>9.0f} "
            f"{case['margin']:>8.0f}x",
        ]
    if case:
        return [f"{name}: skipped ({case.get('skipped')})"]
    return []


def _closed_loop_line(loop: Mapping[str, Any]) -> str:
    return (
        f"closed loop claytor: {loop['mission_s']:.0f} s of mission in {loop['wall_s']:.1f} s "
        f"wall ({loop['process_s']:.1f} s CPU): real-time factor "
        f"{loop['realtime_factor_wall']:.1f} (CPU {loop['realtime_factor_cpu']:.1f})"
    )


def _scaling_rows(sc: Mapping[str, Any]) -> list[str]:
    """The step per bin count (2 × 2-D and 3-D) and per fan, with the growth exponents."""
    lines = ["", "scaling (Avoider.step p50 / p99 us)"]
    for n_bins, c in sc["bins"]["cases"].items():
        lines.append(
            f"  9 beams x {n_bins:>4s} bins  2x2d {_fmt(c['2x2d']['step_us']['p50']):>8s} / "
            f"{_fmt(c['2x2d']['step_us']['p99']):>8s}   3d {_fmt(c['3d']['step_us']['p50']):>8s}"
            f" / {_fmt(c['3d']['step_us']['p99']):>8s}"
        )
    lines.append(
        f"  growth exponent vs cells: 2x2d {sc['bins']['exponent_2x2d']:.2f}, "
        f"3d {sc['bins']['exponent_3d']:.2f}"
    )
    for c in sc["beams"]["cases"].values():
        lines.append(
            f"  fan {c['geometry']:>22s} 2x2d ({c['n_cells']:>6d} cells) "
            f"{_fmt(c['step_us']['p50']):>8s} / {_fmt(c['step_us']['p99']):>8s}"
        )
    lines.append(f"  growth exponent vs cells: 2x2d {sc['beams']['exponent_2x2d']:.2f}")
    return lines


def _import_rows(imp: Mapping[str, Any]) -> list[str]:
    return [
        "",
        f"import: onboard core {imp['onboard_core']:.2f} s (-X importtime "
        f"{imp['onboard_core_importtime_s']:.2f} s), whole toolkit {imp['fewbeam_all']:.2f} s; "
        f"beyond an interpreter start of {imp['interpreter_start_s']:.2f} s",
    ]


def _speedup_rows(speedups: Mapping[str, Any]) -> list[str]:
    """Each part's speed-up over its oracle (full runs only; none otherwise)."""
    if not speedups:
        return []
    lines = ["", "speed-up over the simplest correct implementation (oracle / fast p50)"]
    for rep, parts in speedups.items():
        text = ", ".join(f"{k.replace('_', ' ')} {v['speedup']:,.0f}x" for k, v in parts.items())
        lines.append(f"  {rep}: {text}")
    return lines


def _goal_rows(goals: list[Mapping[str, Any]]) -> list[str]:
    lines = ["", "goals"]
    for g in goals:
        state = "n/a" if g["met"] is None else "met" if g["met"] else "MISSED"
        op = "<=" if g["kind"] == "max" else ">="
        lines.append(f"  {g['goal']:36s} {_fmt(g['value'], 2):>12s} {op} {g['bound']:g}: {state}")
    return lines
