"""Analysis: Wilson intervals against published values, summaries, figures, report."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from campaign_helpers import HERE, toy_campaign, toy_run
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam.campaign import layout_order, read_results, run_campaign, summarise, wilson_interval
from fewbeam.errors import FileFormatError
from fewbeam.plots import campaign_figures

pytestmark = pytest.mark.tools


def _newcombe() -> list[tuple[int, int, float, float]]:
    with (HERE / "data" / "wilson_newcombe1998.csv").open(encoding="utf-8") as f:
        rows = [r for r in csv.DictReader(line for line in f if not line.startswith("#"))]
    return [(int(r["successes"]), int(r["n"]), float(r["lower"]), float(r["upper"])) for r in rows]


@pytest.mark.parametrize(("k", "n", "lo", "hi"), _newcombe())
def test_wilson_matches_newcombe_1998(k: int, n: int, lo: float, hi: float) -> None:
    got = wilson_interval(k, n)
    assert got == pytest.approx((lo, hi), abs=5e-5)


def _slow_wilson(k: int, n: int) -> tuple[float, float]:
    """The interval as the set of p that the score test does not reject, on a fine grid."""
    p = np.linspace(0.0, 1.0, 200_001)
    ok = p[np.abs(k / n - p) <= 1.959963984540054 * np.sqrt(p * (1 - p) / n)]
    return float(ok.min()), float(ok.max())


@given(st.integers(1, 40), st.data())
@settings(max_examples=15, deadline=None)
def test_wilson_is_the_score_test_inversion(n: int, data: st.DataObject) -> None:
    k = data.draw(st.integers(0, n))
    lo, hi = wilson_interval(k, n)
    slo, shi = _slow_wilson(k, n)
    assert lo == pytest.approx(slo, abs=1e-5)
    assert hi == pytest.approx(shi, abs=1e-5)
    assert 0.0 <= lo <= k / n <= hi <= 1.0


def test_wilson_of_no_trials_is_undefined() -> None:
    assert all(np.isnan(wilson_interval(0, 0)))


def test_layouts_sort_by_beam_count() -> None:
    assert layout_order(["fan8", "h5", "fan16", "single"]) == ["single", "h5", "fan8", "fan16"]


def test_summary_counts_agree_with_the_rows(tmp_path: Path) -> None:
    c = toy_campaign(n_enc=30)
    result = run_campaign(c, tmp_path, workers=0, run_function=toy_run, figures=campaign_figures)
    assert result.summary_path is not None
    assert result.report_path is not None
    summary = json.loads(result.summary_path.read_text(encoding="utf-8"))
    rows = read_results(tmp_path).to_pylist()
    assert summary == json.loads(json.dumps(summarise(c, read_results(tmp_path))))
    assert list(summary["by_layout"]) == ["single", "h3"]
    for layout, s in summary["by_layout"].items():
        mine = [r for r in rows if r["layout"] == layout]
        k = sum(r["collided"] for r in mine)
        assert s["n"] == len(mine) == 30
        assert s["collision"]["count"] == k
        lo, hi = wilson_interval(k, len(mine))
        assert s["collision"]["ci95"] == pytest.approx([lo, hi], abs=1e-6)
        ranges = [r["first_takeover_range_m"] for r in mine if r["straight_path_clearance_m"] <= 0]
        assert s["detection_range_m"]["q50"] == pytest.approx(np.median(ranges), abs=1e-6)
        fa = np.mean([r["false_alarm_rate_per_min"] for r in mine])
        assert s["false_alarm_rate_per_min"] == pytest.approx(fa, abs=1e-6)
    assert len(summary["by_cell"]) == 2
    assert [p["layout"] for p in summary["tradeoff"]] == ["single", "h3"]
    report = result.report_path.read_text(encoding="utf-8")
    assert "| single | 30 |" in report
    assert "(figures/collision_rate.png)" in report


def test_reading_something_else_is_a_file_format_error(tmp_path: Path) -> None:
    bogus = tmp_path / "results.parquet"
    bogus.write_bytes(b"not parquet")
    with pytest.raises(FileFormatError, match=r"results\.parquet: not a readable Parquet file"):
        read_results(tmp_path)
