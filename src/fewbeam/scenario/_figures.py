"""The figure function a run's outputs take: handed in by the caller, so scenario draws nothing."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from fewbeam.io import RunLog

__all__ = ["RunFigures"]


class RunFigures(Protocol):
    """Writes a run's figures into ``out_dir`` and returns their file names.

    :func:`fewbeam.plots.run_figures` is one; the ``fewbeam run`` command hands it to
    :func:`~fewbeam.scenario.run_scenario`.

    Parameters
    ----------
    log
        The run log, as written to ``run.nc``.
    out_dir
        The run's output folder (it exists).
    occupancy
        The avoider's occupancy grids at the closest approach, by grid kind.
    occupancy_time_s
        The ping time of ``occupancy`` (s).
    risk_tolerance
        The decision's risk tolerance, for the risk figure.
    """

    def __call__(
        self,
        log: RunLog,
        out_dir: Path,
        *,
        occupancy: Mapping[str, npt.NDArray[np.floating[Any]]] | None,
        occupancy_time_s: float | None,
        risk_tolerance: float | None,
    ) -> list[str]: ...
