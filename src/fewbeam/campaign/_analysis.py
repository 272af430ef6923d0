"""Campaign analysis: rates with Wilson intervals, per cell and per layout; the report.

Collision rates are binomial proportions; their 95 % interval is Wilson's score interval
(E. B. Wilson, "Probable inference, the law of succession, and statistical inference",
J. Am. Stat. Assoc. 22 (1927) 209-212, doi:10.1080/01621459.1927.10502953):

.. math::

    \\frac{\\hat p + z^2/2n}{1 + z^2/n} \\pm \\frac{z}{1 + z^2/n}
    \\sqrt{\\frac{\\hat p (1-\\hat p)}{n} + \\frac{z^2}{4n^2}}, \\qquad z = 1.96,

which, unlike the normal approximation, stays inside [0, 1] and behaves at 0 and n
collisions. Only rows with ``status = "ok"`` enter the rates; errors are counted apart.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt
import pyarrow as pa
import pyarrow.compute as pc

from fewbeam.campaign._config import Campaign
from fewbeam.campaign._load import campaign_fingerprint
from fewbeam.campaign._rates import wilson_interval
from fewbeam.campaign._safety import safety_markdown, safety_summary
from fewbeam.io import write_json_atomic, write_text_atomic

__all__ = ["CampaignFigures", "layout_order", "summarise", "wilson_interval", "write_analysis"]


class CampaignFigures(Protocol):
    """Writes a campaign's figures into ``out_dir`` and returns them, name → path.

    :func:`fewbeam.plots.campaign_figures` is one; the ``fewbeam campaign`` command hands it
    to :func:`~fewbeam.campaign.run_campaign`, so the analysis draws nothing itself.

    Parameters
    ----------
    table
        The campaign's rows (``results.parquet``).
    summary
        The campaign's summary (``summary.json``'s content).
    out_dir
        The folder for the figures (created by the function).
    """

    def __call__(
        self, table: pa.Table, summary: Mapping[str, Any], out_dir: str | Path
    ) -> Mapping[str, Path]: ...


def layout_order(layouts: Sequence[str]) -> list[str]:
    """Layouts from fewest to most beams: single, h3, h5, cross9, then fans by size.

    >>> layout_order(["cross9", "fan32", "single", "h5", "h3"])
    ['single', 'h3', 'h5', 'cross9', 'fan32']
    """
    rank = {"single": 1, "h3": 3, "h5": 5, "cross9": 9}

    def key(name: str) -> tuple[int, str]:
        m = re.fullmatch(r"fan(\d+)", name)
        return (rank.get(name, 10_000 + int(m.group(1)) if m else 99_999), name)

    return sorted(set(layouts), key=key)


def _num(x: float) -> float | None:
    return round(float(x), 6) if math.isfinite(x) else None


def _col(table: pa.Table, name: str) -> npt.NDArray[Any]:
    values = table.column(name).to_pylist()
    if table.schema.field(name).type == pa.bool_():
        return np.array([bool(v) if v is not None else False for v in values], dtype=bool)
    if pa.types.is_floating(table.schema.field(name).type) or pa.types.is_integer(
        table.schema.field(name).type
    ):
        return np.array([math.nan if v is None else float(v) for v in values], dtype=float)
    return np.array(values, dtype=object)


def _rate(k: int, n: int) -> dict[str, Any]:
    lo, hi = wilson_interval(k, n)
    return {"n": n, "count": k, "rate": _num(k / n) if n else None, "ci95": [_num(lo), _num(hi)]}


def _mean(x: npt.NDArray[np.float64]) -> float | None:
    x = x[np.isfinite(x)]
    return _num(float(x.mean())) if x.size else None


def _quantiles(x: npt.NDArray[np.float64]) -> dict[str, float | None]:
    x = x[np.isfinite(x)]
    names = ("q10", "q25", "q50", "q75", "q90")
    if x.size == 0:
        return dict.fromkeys(names)
    qs = np.quantile(x, [0.1, 0.25, 0.5, 0.75, 0.9])
    return {n: _num(float(q)) for n, q in zip(names, qs, strict=True)}


def _stats(table: pa.Table) -> dict[str, Any]:
    status = _col(table, "status")
    ok = status == "ok"
    t = table.filter(pa.array(ok))
    n = t.num_rows
    collided = _col(t, "collided")
    obstacle_hit = _col(t, "collided_with_obstacle")
    straight = _col(t, "straight_path_clearance_m")
    on_track = np.isfinite(straight) & (straight <= 0.0)
    off_track = np.isfinite(straight) & (straight > 0.0)
    unnecessary = _col(t, "unnecessary_manoeuvre")
    detect = _col(t, "first_takeover_range_m")
    fa_rate = _col(t, "false_alarm_rate_per_min")
    fa_count = _col(t, "false_alarm_count")
    dev = _col(t, "path_deviation_mean_m")
    clear = _col(t, "obstacle_clearance_m")
    wall = _col(t, "wall_time_s")
    cpu = _col(t, "cpu_time_s")
    detected = on_track & np.isfinite(detect)
    return {
        "n": n,
        "errors": int((~ok).sum()),
        "collision": _rate(int(collided.sum()), n),
        "obstacle_collision": _rate(int(obstacle_hit.sum()), n),
        "collision_when_on_track": _rate(int((collided & on_track).sum()), int(on_track.sum())),
        "unnecessary_manoeuvre_when_off_track": _rate(
            int((unnecessary & off_track).sum()), int(off_track.sum())
        ),
        "detection_when_on_track": _rate(int(detected.sum()), int(on_track.sum())),
        "detection_range_m": _quantiles(detect[on_track]),
        "false_alarm_rate_per_min": _mean(fa_rate),
        "false_alarm_count": int(fa_count[np.isfinite(fa_count)].sum()),
        "path_deviation_mean_m": _mean(dev),
        "obstacle_clearance_m": _quantiles(clear),
        "wall_time_mean_s": _mean(wall),
        "cpu_time_mean_s": _mean(cpu),
    }


def _groups(table: pa.Table, keys: Sequence[str]) -> list[tuple[tuple[Any, ...], pa.Table]]:
    cols = [table.column(k).to_pylist() for k in keys]
    index: dict[tuple[Any, ...], list[int]] = {}
    for i, values in enumerate(zip(*cols, strict=True)):
        index.setdefault(tuple(values), []).append(i)
    return [(k, table.take(v)) for k, v in index.items()]


def summarise(campaign: Campaign, table: pa.Table) -> dict[str, Any]:
    """The campaign's summary (what ``summary.json`` holds).

    Keys: ``campaign``, ``fingerprint``, ``n_runs``, ``n_rows``, ``errors``, ``overall``,
    ``by_layout`` (layout → statistics), ``by_cell`` (one entry per cell with its grid
    values), ``tradeoff`` (per layout and sensitivity: collision rate and false-alarm
    rate, the points of the trade-off curve) and ``safety`` (collision rates per avoider ×
    vehicle × speed on avoidable runs and the targets:
    :func:`fewbeam.campaign._safety.safety_summary`). Statistics are those of every group: ``n``
    ok runs, ``errors``, ``collision`` (count, rate, ``ci95`` Wilson), the same for obstacle
    collisions, for collisions among runs whose straight path would have hit, detection
    among those and its range quantiles (m), unnecessary manoeuvres among runs whose
    straight path would have missed, false alarms (mean rate per minute, total count),
    mean path deviation (m), obstacle-clearance quantiles (m) and mean wall and CPU
    time per run (s).
    """
    grid = list(campaign.grid_factors)
    by_layout = {
        str(k[0]): _stats(t)
        for k, t in sorted(
            _groups(table, ["layout"]),
            key=lambda kt: layout_order(table.column("layout").to_pylist()).index(kt[0][0]),
        )
    }
    by_cell = []
    for (cell_id,), t in sorted(_groups(table, ["cell_id"])):
        values = {k: t.column(k)[0].as_py() for k in grid}
        by_cell.append({"cell_id": cell_id, "factors": values, **_stats(t)})
    tradeoff = []
    for (layout, sens), t in _groups(table, ["layout", "sensitivity_db"]):
        s = _stats(t)
        tradeoff.append(
            {
                "layout": layout,
                "sensitivity_db": sens,
                "n": s["n"],
                "collision_rate": s["collision"]["rate"],
                "collision_ci95": s["collision"]["ci95"],
                "false_alarm_rate_per_min": s["false_alarm_rate_per_min"],
                "unnecessary_manoeuvre_rate": s["unnecessary_manoeuvre_when_off_track"]["rate"],
            }
        )
    order = layout_order([str(r["layout"]) for r in tradeoff])
    tradeoff.sort(key=lambda r: (order.index(str(r["layout"])), float(r["sensitivity_db"])))
    return {
        "campaign": campaign.campaign.name,
        "description": campaign.campaign.description,
        "fingerprint": campaign_fingerprint(campaign),
        "avoidance": campaign.campaign.avoidance,
        "n_runs": campaign.n_runs,
        "n_rows": table.num_rows,
        "grid_factors": grid,
        "random_factors": list(campaign.random_factors),
        "overall": _stats(table),
        "by_layout": by_layout,
        "by_cell": by_cell,
        "tradeoff": tradeoff,
        "safety": safety_summary(table, campaign.avoider.margin_m),
    }


def _fmt_rate(r: dict[str, Any]) -> str:
    if r["rate"] is None:
        return "–"
    lo, hi = r["ci95"]
    return f"{r['rate']:.3f} [{lo:.3f}, {hi:.3f}] ({r['count']}/{r['n']})"


def _fmt(x: float | None, spec: str = ".2f") -> str:
    return "–" if x is None else format(x, spec)


def report_markdown(summary: dict[str, Any], figures: dict[str, str]) -> str:
    """The Markdown report: tables per layout and per cell, figures, errors."""
    lines = [f"# Campaign `{summary['campaign']}`", ""]
    if summary["description"]:
        lines += [summary["description"].strip(), ""]
    o = summary["overall"]
    lines += [
        f"{summary['n_rows']} of {summary['n_runs']} runs have a row; {o['n']} ran to the end, "
        f"{o['errors']} raised. Avoidance {'on' if summary['avoidance'] else 'OFF'}. "
        "Rates are given with their Wilson 95 % interval and the count.",
        "",
        "## Per beam layout",
        "",
        "| layout | runs | collision rate | collision when on track | detected (on track) "
        "| detection range q10/q50/q90 (m) | false alarms /min | unnecessary manoeuvres "
        "(off track) | mean path deviation (m) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for layout, s in summary["by_layout"].items():
        d = s["detection_range_m"]
        lines.append(
            f"| {layout} | {s['n']} | {_fmt_rate(s['collision'])} "
            f"| {_fmt_rate(s['collision_when_on_track'])} "
            f"| {_fmt_rate(s['detection_when_on_track'])} "
            f"| {_fmt(d['q10'], '.1f')} / {_fmt(d['q50'], '.1f')} / {_fmt(d['q90'], '.1f')} "
            f"| {_fmt(s['false_alarm_rate_per_min'], '.3f')} "
            f"| {_fmt_rate(s['unnecessary_manoeuvre_when_off_track'])} "
            f"| {_fmt(s['path_deviation_mean_m'])} |"
        )
    lines.append("")
    if summary.get("safety") is not None:
        lines += safety_markdown(summary["safety"])
    captions = {
        "collision_rate_by_avoider": "Collision rate on avoidable on-track runs per avoider, "
        "vehicle and speed (Wilson 95 % intervals).",
        "collision_rate": "Collision rate per beam layout (Wilson 95 % intervals).",
        "detection_range": "First-takeover (detection) range of obstacles on the track.",
        "tradeoff": "Collision rate against false-alarm rate across sensitivities.",
        "clearance": "Closest approach to the obstacle, per layout.",
    }
    if figures:
        lines += ["## Figures", ""]
        for name, rel in figures.items():
            lines += [
                f"![{captions.get(name, name)}]({rel})",
                "",
                f"*{captions.get(name, name)}*",
                "",
            ]
    if len(summary["by_cell"]) > len(summary["by_layout"]):
        lines += [
            "## Per cell",
            "",
            "| cell | factors | runs | collision rate | false alarms /min |",
            "|---|---|---|---|---|",
        ]
        for c in summary["by_cell"]:
            factors = ", ".join(f"{k}={v}" for k, v in c["factors"].items())
            lines.append(
                f"| {c['cell_id']} | {factors} | {c['n']} | {_fmt_rate(c['collision'])} "
                f"| {_fmt(c['false_alarm_rate_per_min'], '.3f')} |"
            )
        lines.append("")
    lines += [
        "## Reproduce",
        "",
        "Every run is a pure function of the campaign and its index; one run alone:",
        "",
        "```python",
        "from fewbeam.campaign import run_one",
        f"row = run_one({summary['campaign']!r}, 'c0000-e000000')",
        "```",
        "",
        f"Campaign fingerprint `{summary['fingerprint']}`.",
        "",
    ]
    return "\n".join(lines)


def _error_lines(table: pa.Table, limit: int = 20) -> list[str]:
    errs = table.filter(pc.equal(table.column("status"), "error"))
    lines = []
    for r in errs.select(["run_id", "run_seed", "error"]).to_pylist()[:limit]:
        lines.append(f"- `{r['run_id']}` (seed {r['run_seed']}): {r['error']}")
    if errs.num_rows > limit:
        lines.append(f"- … and {errs.num_rows - limit} more (see results.parquet)")
    return lines


def write_analysis(
    campaign: Campaign,
    table: pa.Table,
    out_dir: Path,
    *,
    figures: CampaignFigures | None = None,
) -> tuple[Path, Path]:
    """Write ``summary.json``, the figures and ``report.md``; returns the two paths.

    ``figures`` draws the figures into ``out_dir / "figures"`` (e.g.
    :func:`fewbeam.plots.campaign_figures`); without it the report links none.
    """
    summary = summarise(campaign, table)
    summary_path = write_json_atomic(out_dir / "summary.json", summary)
    written: dict[str, str] = {}
    if figures is not None and table.num_rows:
        paths = figures(table, summary, out_dir / "figures")
        written = {k: str(p.relative_to(out_dir)) for k, p in paths.items()}
    text = report_markdown(summary, written)
    errors = _error_lines(table)
    if errors:
        text += "\n## Errors\n\n" + "\n".join(errors) + "\n"
    report_path = write_text_atomic(out_dir / "report.md", text)
    return summary_path, report_path
