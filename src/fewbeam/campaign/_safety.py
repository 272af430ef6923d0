"""The safety summary: collision rates per avoider, vehicle and speed, and their targets.

Computed for every campaign (``summary.json``'s ``safety``), read in ``docs/campaigns.md``:

- **on-track** runs are those whose straight path would have hit the obstacle
  (``straight_path_clearance_m <= 0``); **off-track** runs are those it would have missed
  by more than the avoider's margin (``> avoider.margin_m``); the near misses in between
  are in neither (a manoeuvre there is prudence, a collision is counted as *induced*);
- the **collision table** holds, per avoider × vehicle × speed, the avoidable on-track runs
  (``avoidable`` true, or not computed), their collisions (the hull touched anything),
  the rate and its Wilson 95 % interval; the same pooled per avoider;
- **unnecessary manoeuvres** are the share of off-track runs in which the avoider took
  control; **induced collisions** the collisions of runs the straight path would have
  survived; **side reversals** the mean per avoidable on-track run
  (:func:`fewbeam.scenario._metrics.side_reversals`) and the share with at least one;
- the **targets** of issue 12, each with its measured value and ``met`` (``None`` when it
  cannot be measured: the avoider is not in the campaign or has no such runs), and a
  ``detail`` where the data say why one is missed: the first takeovers' causes of the
  unnecessary manoeuvres (``takeover_cause``), or that neither avoider collided.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import pyarrow as pa

from fewbeam.campaign._config import AVOIDER_KINDS
from fewbeam.campaign._rates import wilson_interval
from fewbeam.campaign._run import TAKEOVER_CAUSES

__all__ = ["TARGETS", "safety_markdown", "safety_summary"]

#: The targets: id → requirement as text.
TARGETS = {
    "pooled_rate": "default: pooled collision rate <= 1 %",
    "pooled_upper": "default: upper Wilson 95 % bound of the pooled rate <= 2 %",
    "worst_cell": "default: no vehicle x speed cell above 3 %",
    "unnecessary": "default: unnecessary manoeuvres <= 10 % of off-track runs",
    "beats_paper": "default beats paper (intervals do not overlap)",
    "beats_threshold": "default beats threshold (intervals do not overlap)",
}
_VEHICLES = ("kinematic", "remus100")


def _num(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), 6)


def _rate(k: int, n: int) -> dict[str, Any]:
    lo, hi = wilson_interval(k, n)
    return {
        "n": n,
        "count": k,
        "rate": _num(k / n) if n else None,
        "ci95": [_num(lo), _num(hi)],
    }


def _column(table: pa.Table, name: str, default: Any) -> list[Any]:
    if name not in table.column_names:
        return [default] * table.num_rows
    return [default if v is None else v for v in table.column(name).to_pylist()]


class _Rows:
    """The ok rows as arrays, with the masks of the summary."""

    def __init__(self, table: pa.Table, margin_m: float) -> None:
        ok = np.array([s == "ok" for s in _column(table, "status", "error")], dtype=bool)
        t = table.filter(pa.array(ok))
        self.avoider = np.array(_column(t, "avoider", "default"), dtype=object)
        self.vehicle = np.array(_column(t, "vehicle", "kinematic"), dtype=object)
        self.speed = np.array(_column(t, "speed_mps", math.nan), dtype=float)
        straight = np.array(_column(t, "straight_path_clearance_m", math.nan), dtype=float)
        self.collided = np.array(_column(t, "collided", False), dtype=bool)
        self.took_over = np.array(_column(t, "takeover_count", 0), dtype=float) > 0
        self.avoidance = np.array(_column(t, "avoidance", True), dtype=bool)
        self.reversals = np.array(_column(t, "side_reversals", 0), dtype=float)
        self.cause = np.array(_column(t, "takeover_cause", ""), dtype=object)
        avoidable = np.array(_column(t, "avoidable", True), dtype=bool)
        self.on_track = np.isfinite(straight) & (straight <= 0.0)
        self.off_track = np.isfinite(straight) & (straight > margin_m)
        self.survivable = np.isfinite(straight) & (straight > 0.0)
        self.judged = self.on_track & avoidable
        self.unavoidable = self.on_track & ~avoidable


def _group(r: _Rows, mask: npt.NDArray[np.bool_]) -> dict[str, Any]:
    judged = mask & r.judged
    off = mask & r.off_track
    n = int(judged.sum())
    rev = r.reversals[judged]
    return {
        "collision": _rate(int((r.collided & judged).sum()), n),
        "unavoidable_on_track": int((mask & r.unavoidable).sum()),
        "unnecessary_manoeuvre": _rate(
            int((off & r.took_over & r.avoidance).sum()), int(off.sum())
        ),
        "unnecessary_causes": {
            c: int((off & r.took_over & r.avoidance & (r.cause == c)).sum())
            for c in TAKEOVER_CAUSES
        },
        "induced_collisions": int((mask & r.survivable & r.collided).sum()),
        "side_reversals_mean": _num(float(rev.mean())) if rev.size else None,
        "side_reversal_runs": _rate(int((rev > 0).sum()), n),
    }


def _order(values: Sequence[Any], known: Sequence[str]) -> list[Any]:
    return sorted(set(values), key=lambda v: (known.index(v) if v in known else len(known), v))


def safety_summary(table: pa.Table, margin_m: float) -> dict[str, Any]:
    """The ``safety`` block of ``summary.json`` (see the module docstring).

    Parameters
    ----------
    table
        The results (``results.parquet``); rows without the avoider, vehicle or
        avoidability columns count as ``default``, ``kinematic`` and avoidable.
    margin_m
        The avoider's margin: off-track runs clear the obstacle by more.

    Returns
    -------
    dict
        ``avoiders``, ``table`` (per avoider × vehicle × speed), ``pooled`` (per
        avoider), ``targets`` (list of ``{id, requirement, measured, met}``) and
        ``targets_met`` (all measured and met).
    """
    r = _Rows(table, margin_m)
    avoiders = _order(list(r.avoider), AVOIDER_KINDS)
    rows = []
    for a in avoiders:
        for v in _order(
            [x for x, y in zip(r.vehicle, r.avoider, strict=True) if y == a], _VEHICLES
        ):
            mask_av = (r.avoider == a) & (r.vehicle == v)
            for u in sorted({float(x) for x in r.speed[mask_av] if math.isfinite(x)}):
                mask = mask_av & (r.speed == u)
                rows.append({"avoider": a, "vehicle": v, "speed_mps": u, **_group(r, mask)})
    pooled = {a: _group(r, r.avoider == a) for a in avoiders}
    targets = _targets(rows, pooled)
    measured = [t["met"] for t in targets]
    return {
        "margin_m": margin_m,
        "avoiders": avoiders,
        "table": rows,
        "pooled": pooled,
        "targets": targets,
        "targets_met": bool(measured) and all(m is True for m in measured),
    }


def _target(key: str, measured: Any, met: bool | None, detail: str = "") -> dict[str, Any]:
    return {
        "id": key,
        "requirement": TARGETS[key],
        "measured": measured,
        "met": met,
        "detail": detail,
    }


#: What each takeover cause means, for a missed ``unnecessary`` target.
_CAUSE_TEXT = {
    "plan": "the helm's plan turned towards it",
    "centre_sector": "it lay in the centre sector",
    "beside": "it lay beside the centre sector (leakage, spreading, clutter or a boat)",
}


def _targets(rows: list[dict[str, Any]], pooled: dict[str, Any]) -> list[dict[str, Any]]:
    d = pooled.get("default")
    out = []
    c = d["collision"] if d else None
    rate = c["rate"] if c else None
    hi = c["ci95"][1] if c else None
    out.append(_target("pooled_rate", rate, None if rate is None else rate <= 0.01))
    out.append(_target("pooled_upper", hi, None if hi is None else hi <= 0.02))
    cells = [x for x in rows if x["avoider"] == "default" and x["collision"]["n"]]
    if cells:
        worst = max(cells, key=lambda x: x["collision"]["rate"])
        value = {
            "rate": worst["collision"]["rate"],
            "vehicle": worst["vehicle"],
            "speed_mps": worst["speed_mps"],
        }
        out.append(_target("worst_cell", value, worst["collision"]["rate"] <= 0.03))
    else:
        out.append(_target("worst_cell", None, None))
    u = d["unnecessary_manoeuvre"]["rate"] if d else None
    detail = ""
    if d and u is not None and u > 0.10:
        causes = d["unnecessary_causes"]
        parts = [f"{n} {_CAUSE_TEXT[c]}" for c, n in causes.items() if n]
        if parts:
            detail = "first takeovers: " + "; ".join(parts)
    out.append(_target("unnecessary", u, None if u is None else u <= 0.10, detail))
    for other in ("paper", "threshold"):
        o = pooled.get(other)
        o_lo = o["collision"]["ci95"][0] if o and o["collision"]["n"] else None
        if hi is None or o_lo is None:
            out.append(_target(f"beats_{other}", None, None))
        else:
            value = {"default_upper": hi, f"{other}_lower": o_lo}
            detail = ""
            o_count = o["collision"]["count"] if o else None
            if not hi < o_lo and c and c["count"] == 0 and o_count == 0:
                detail = f"neither collided: these encounters cannot tell {other} from default"
            out.append(_target(f"beats_{other}", value, hi < o_lo, detail))
    return out


def _fmt_rate(r: dict[str, Any]) -> str:
    if r["rate"] is None:
        return "–"
    lo, hi = r["ci95"]
    return f"{r['rate']:.3f} [{lo:.3f}, {hi:.3f}] ({r['count']}/{r['n']})"


def _fmt_measured(m: Any) -> str:
    if m is None:
        return "–"
    if isinstance(m, dict):
        return ", ".join(
            f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}" for k, v in m.items()
        )
    return f"{m:.3f}"


def safety_markdown(safety: dict[str, Any]) -> list[str]:
    """The report's *Safety* section: the collision table, the pooled rates, the targets."""
    lines = [
        "## Safety (avoidable runs)",
        "",
        "Collisions among the avoidable runs whose straight path would have hit the obstacle, "
        "with Wilson 95 % intervals; unnecessary manoeuvres among the runs it would have "
        f"missed by more than the margin ({safety['margin_m']:g} m).",
        "",
        "| avoider | vehicle | speed (m/s) | collision rate | not avoidable | "
        "unnecessary manoeuvres | side reversals / run |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in safety["table"]:
        rev = row["side_reversals_mean"]
        lines.append(
            f"| {row['avoider']} | {row['vehicle']} | {row['speed_mps']:g} "
            f"| {_fmt_rate(row['collision'])} | {row['unavoidable_on_track']} "
            f"| {_fmt_rate(row['unnecessary_manoeuvre'])} "
            f"| {'–' if rev is None else format(rev, '.2f')} |"
        )
    lines += [
        "",
        "| avoider (pooled) | collision rate | unnecessary manoeuvres | induced collisions "
        "| runs with a side reversal |",
        "|---|---|---|---|---|",
    ]
    for name, p in safety["pooled"].items():
        lines.append(
            f"| {name} | {_fmt_rate(p['collision'])} | {_fmt_rate(p['unnecessary_manoeuvre'])} "
            f"| {p['induced_collisions']} | {_fmt_rate(p['side_reversal_runs'])} |"
        )
    lines += ["", "### Targets", "", "| target | measured | | why |", "|---|---|---|---|"]
    for t in safety["targets"]:
        verdict = {True: "met", False: "**missed**", None: "not measured"}[t["met"]]
        lines.append(
            f"| {t['requirement']} | {_fmt_measured(t['measured'])} | {verdict} "
            f"| {t.get('detail', '')} |"
        )
    lines.append("")
    return lines
