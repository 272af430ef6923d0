"""``run_scenario``: a validated scenario in, the run's files and summary out."""

from __future__ import annotations

import datetime as _dt
from collections.abc import Callable
from pathlib import Path
from typing import Any

from fewbeam.scenario._config import Scenario
from fewbeam.scenario._config_build import build_run_setup
from fewbeam.scenario._figures import RunFigures
from fewbeam.scenario._output import write_run_outputs
from fewbeam.scenario._runner import run_closed_loop

__all__ = ["run_scenario"]


def run_scenario(
    scenario: Scenario,
    out_dir: str | Path,
    *,
    progress: Callable[[float], None] | None = None,
    figures: RunFigures | None = None,
    created_utc: str | None = None,
) -> dict[str, Any]:
    """Build, run and record one closed-loop scenario.

    Parameters
    ----------
    scenario
        A validated scenario (:func:`load_scenario`).
    out_dir
        Where ``run.nc``, the figures and ``summary.json`` go (created if missing).
    progress
        Called with the fraction of the mission time simulated.
    figures
        Draws the figures (e.g. :func:`fewbeam.plots.run_figures`, as ``fewbeam run``
        does); none without it.
    created_utc
        Creation stamp for the run log's provenance; the current UTC time if omitted (the
        only wall-clock reading of a run: nothing simulated depends on it, and it is not
        in the summary).

    Returns
    -------
    dict
        The summary, as written to ``summary.json``.
    """
    setup = build_run_setup(scenario)
    record = run_closed_loop(setup, progress=progress)
    stamp = created_utc or _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    return write_run_outputs(record, out_dir, created_utc=stamp, figures=figures)
