"""A rich progress bar for campaigns: runs done, failures, ETA (private module)."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import Any

from fewbeam.campaign._execute import CampaignProgress

__all__ = ["rich_progress"]


@contextlib.contextmanager
def rich_progress(
    console: Any = None, *, description: str = "campaign"
) -> Iterator[Callable[[CampaignProgress], None]]:
    """A progress callback for :func:`~fewbeam.campaign.run_campaign` drawing a rich bar.

    The bar shows runs done of those to do, the failures (error rows and lost runs), the
    runs already done before, and the estimated time left. Use it as::

        with rich_progress() as progress:
            result = run_campaign("beams", "out/beams", workers=2, progress=progress)

    Parameters
    ----------
    console
        A ``rich.console.Console`` (default: a new one on stderr).
    description
        Text before the bar.
    """
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

    con = console if console is not None else Console(stderr=True)
    bar = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[extra]}"),
        console=con,
        transient=False,
    )
    task = bar.add_task(description, total=None, extra="")

    def update(p: CampaignProgress) -> None:
        eta = "–" if p.eta_s is None else f"{p.eta_s:,.0f} s"
        extra = f"failed {p.failed}, lost {p.lost}, before {p.skipped}, ETA {eta}"
        bar.update(task, total=p.todo, completed=p.done + p.lost, extra=extra)

    with bar:
        yield update
