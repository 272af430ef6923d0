"""Running a campaign: serially, on a local Dask cluster, or on any Dask scheduler.

The driver (this process) decides which runs are missing, submits them to the workers a
window at a time (so memory stays bounded however large the campaign), collects them with
``as_completed`` and writes each finished run's row at once (:mod:`._store`). Workers
only compute; they never touch the output folder, so any Dask cluster works, with or
without a shared file system.

Failure handling (tested in ``tests/campaign``):

- a run that raises → an error row, the campaign goes on;
- a worker that dies → Dask retries its runs elsewhere; a run that cannot be finished
  (``KilledWorker``) gets no row and is counted as *lost*: the next invocation does it;
- Ctrl-C (``KeyboardInterrupt``) → pending futures cancelled, the cluster closed, every
  written row kept; the interrupt is re-raised for the caller;
- the scheduler gone → :class:`~fewbeam.errors.CampaignError` after the rows received.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fewbeam.campaign._analysis import CampaignFigures, write_analysis
from fewbeam.campaign._config import Campaign
from fewbeam.campaign._load import campaign_fingerprint, load_campaign
from fewbeam.campaign._plan import cell_values, parse_run_id, run_id, run_indices
from fewbeam.campaign._run import RunFunction, execute_run
from fewbeam.campaign._store import compact, done_run_ids, prepare_out_dir, write_run_row
from fewbeam.errors import CampaignError, ConfigError, FewbeamError, InputError

__all__ = ["CampaignProgress", "CampaignResult", "preflight", "run_campaign", "run_one"]


@dataclass(frozen=True)
class CampaignProgress:
    """Where a campaign stands, handed to the progress callback after every run.

    ``done`` counts rows written in this invocation (``failed`` of them error rows);
    ``skipped`` runs were already done before; ``lost`` runs got no row (their worker
    died for good); ``eta_s`` is ``None`` until a run has finished.
    """

    total: int
    todo: int
    done: int
    failed: int
    skipped: int
    lost: int
    elapsed_s: float
    eta_s: float | None


ProgressCallback = Callable[[CampaignProgress], None]


@dataclass(frozen=True)
class CampaignResult:
    """What an invocation of :func:`run_campaign` did and where its outputs are.

    ``targets`` counts the safety targets met, missed and not measured (``summary.json``'s
    ``safety.targets``) when the campaign varies the avoider and was analysed.
    """

    name: str
    out_dir: Path
    n_runs: int
    n_skipped: int
    n_ran: int
    n_errors: int
    n_lost: int
    n_done: int
    n_workers: int
    wall_time_s: float
    results_path: Path | None
    summary_path: Path | None
    report_path: Path | None
    targets: tuple[int, int, int] | None = None

    @property
    def complete(self) -> bool:
        """Whether every run of the campaign has a row."""
        return self.n_done == self.n_runs

    @property
    def runs_per_minute(self) -> float:
        """Runs finished per minute of wall time in this invocation."""
        return 60.0 * self.n_ran / self.wall_time_s if self.wall_time_s > 0 else math.nan

    def __str__(self) -> str:
        state = "complete" if self.complete else "INCOMPLETE (run the command again)"
        lines = [
            f"campaign {self.name!r}: {state}",
            f"  runs: {self.n_runs} total, {self.n_done} with a row; {self.n_skipped} done "
            f"before, {self.n_ran} run now "
            f"({self.n_errors} errors), {self.n_lost} lost",
            f"  workers: {self.n_workers}, wall time {self.wall_time_s:.1f} s "
            f"({self.runs_per_minute:.1f} runs/min)",
        ]
        for label, path in (
            ("results", self.results_path),
            ("summary", self.summary_path),
            ("report", self.report_path),
        ):
            if path is not None:
                lines.append(f"  {label}: {path}")
        if self.targets is not None:
            met, missed, unmeasured = self.targets
            lines.append(
                f"  safety targets: {met} met, {missed} missed, {unmeasured} not measured "
                "(report.md)"
            )
        return "\n".join(lines)


def _resolve(campaign: Campaign | str | os.PathLike[str]) -> Campaign:
    return campaign if isinstance(campaign, Campaign) else load_campaign(campaign)


def run_one(
    campaign: Campaign | str | os.PathLike[str],
    run: str | int,
    *,
    run_function: RunFunction | None = None,
) -> dict[str, Any]:
    """Run one run of a campaign alone and return its row (nothing is written).

    Parameters
    ----------
    campaign
        A campaign, a campaign file, or a shipped campaign's name.
    run
        Its id (``"c0002-e000017"``) or index.
    run_function
        See :func:`run_campaign`.

    Returns
    -------
    dict
        The row, identical (but for ``wall_time_s``) to the one the campaign writes.

    Examples
    --------
    >>> row = run_one("beams", "c0003-e000005", run_function=lambda c, s: {"collided": False})
    >>> row["layout"], row["status"], row["spawn_key"]
    ('cross9', 'ok', 605)
    """
    c = _resolve(campaign)
    index = parse_run_id(c, str(run))
    return execute_run(c, index, campaign_fingerprint(c), run_function)


class _Tracker:
    def __init__(
        self, total: int, todo: int, skipped: int, progress: ProgressCallback | None
    ) -> None:
        self.total, self.todo, self.skipped = total, todo, skipped
        self.done = self.failed = self.lost = 0
        self.t0 = time.perf_counter()
        self.progress = progress

    def report(self) -> None:
        if self.progress is None:
            return
        elapsed = time.perf_counter() - self.t0
        finished = self.done + self.lost
        eta = elapsed / finished * (self.todo - finished) if finished else None
        self.progress(
            CampaignProgress(
                self.total,
                self.todo,
                self.done,
                self.failed,
                self.skipped,
                self.lost,
                elapsed,
                eta,
            )
        )

    def row(self, out_dir: Path, row: dict[str, Any]) -> None:
        write_run_row(out_dir, row)
        self.done += 1
        self.failed += row["status"] != "ok"
        self.report()


def preflight(campaign: Campaign, max_cells: int = 64) -> None:
    """Build the first run of each cell (up to ``max_cells``) with its avoider, or raise.

    A setting that no run can use (a horizon beyond the sonar's range, say) is a
    configuration error of the campaign, reported before any run starts rather than as
    thousands of identical error rows.

    Raises
    ------
    ConfigError
        Naming the campaign file, the cell and what was wrong.
    """
    from fewbeam.avoider import Avoider
    from fewbeam.campaign._load import campaign_source
    from fewbeam.campaign._plan import build_setup, cell_first_index, run_spec
    from fewbeam.threshold import ThresholdAvoider

    for cell in range(min(campaign.n_cells, max_cells)):
        spec = run_spec(campaign, cell_first_index(campaign, cell))
        try:
            setup = build_setup(campaign, spec)
            if setup.threshold is None:
                Avoider(setup.geometry, setup.avoider)
            else:
                ThresholdAvoider(setup.geometry, setup.threshold)
        except FewbeamError as exc:
            where = ", ".join(f"{k}={v}" for k, v in cell_values(campaign, cell).items())
            raise ConfigError(
                f"cell {cell} ({where or 'base'}): no run can start: {exc}",
                source=campaign_source(campaign),
            ) from None


def _serial(
    campaign: Campaign,
    todo: Sequence[int],
    fingerprint: str,
    run_function: RunFunction | None,
    out_dir: Path,
    tracker: _Tracker,
) -> None:
    for index in todo:
        tracker.row(out_dir, execute_run(campaign, index, fingerprint, run_function))


@contextlib.contextmanager
def _client(workers: int, scheduler: str | None) -> Iterator[Any]:
    import distributed

    Client: Any = distributed.Client
    LocalCluster: Any = distributed.LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as exc:
            raise CampaignError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        try:
            yield client
        finally:
            with contextlib.suppress(Exception):
                client.close(timeout=10)
        return
    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        silence_logs=40,
    )
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            with contextlib.suppress(Exception):
                client.close(timeout=10)
    finally:
        with contextlib.suppress(Exception):
            cluster.close(timeout=20)


def _dask(
    client: Any,
    campaign: Campaign,
    todo: Sequence[int],
    fingerprint: str,
    run_function: RunFunction | None,
    out_dir: Path,
    tracker: _Tracker,
    window: int,
) -> None:
    import distributed

    as_completed: Any = distributed.as_completed

    remote_campaign = client.scatter(campaign, broadcast=True, hash=False)
    pending = iter(todo)
    futures: list[Any] = []

    def submit(index: int) -> Any:
        fut = client.submit(
            execute_run,
            remote_campaign,
            index,
            fingerprint,
            run_function,
            key=f"fewbeam-run-{fingerprint[:12]}-{index}",
            pure=False,
            retries=0,
        )
        futures.append(fut)
        return fut

    queue: Any = as_completed([submit(i) for i in _take(pending, window)])
    scheduler_lost = 0
    try:
        for fut in queue:
            try:
                row = fut.result()
            except Exception as exc:
                tracker.lost += 1
                tracker.report()
                if type(exc).__name__ in ("CancelledError", "CommClosedError") or (
                    client.status not in ("running", "connecting")
                ):
                    scheduler_lost += 1
            else:
                tracker.row(out_dir, row)
            fut.release()
            if scheduler_lost:
                raise CampaignError(
                    f"lost the Dask scheduler after {tracker.done} runs; the rows received are "
                    "written; run the command again to do the missing runs"
                )
            for index in _take(pending, 1):
                queue.add(submit(index))
    except BaseException:
        with contextlib.suppress(Exception):
            client.cancel([f for f in futures if not f.done()], force=True)
        raise


def _take(it: Iterator[int], n: int) -> list[int]:
    out = []
    for _ in range(n):
        nxt = next(it, None)
        if nxt is None:
            break
        out.append(nxt)
    return out


def run_campaign(
    campaign: Campaign | str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: ProgressCallback | None = None,
    run_function: RunFunction | None = None,
    only: Sequence[str | int] | None = None,
    analyse: bool = True,
    figures: CampaignFigures | None = None,
) -> CampaignResult:
    """Run the missing runs of a campaign, write their rows as they finish, then analyse.

    Parameters
    ----------
    campaign
        A validated :class:`Campaign`, a campaign file, or a shipped campaign's name.
    out_dir
        Output folder (created). Holds ``campaign.json``, ``runs/`` while running,
        ``results.parquet``, ``summary.json``, ``report.md`` and ``figures/``. A folder
        holding another campaign's results is refused.
    workers
        Local worker processes (a ``dask.distributed.LocalCluster`` with one thread each).
        ``0`` runs serially in this process, without Dask. Default: the number of CPUs,
        at most the number of missing runs.
    scheduler
        Address of a running Dask scheduler (``tcp://host:8786``) to use instead of a
        local cluster; its workers need fewbeam installed.
    progress
        Called with a :class:`CampaignProgress` at the start and after every run.
    run_function
        ``(campaign, spec) -> measured values``; default :func:`closed_loop_run`. Must be
        picklable by the workers.
    only
        Run just these runs (ids or indices), whether done or not, and rewrite their rows.
    analyse
        Write ``summary.json`` and ``report.md`` when every run is done.
    figures
        With ``analyse``, draws the figures into ``figures/`` (e.g.
        :func:`fewbeam.plots.campaign_figures`, as ``fewbeam campaign`` does); none without.

    Returns
    -------
    CampaignResult

    Raises
    ------
    ConfigError
        The campaign file is invalid, or no run of some cell can start
        (:func:`preflight`, with the default run function).
    InputError
        Both ``workers`` and ``scheduler`` given, or ``workers < 0``.
    CampaignError
        The folder holds another campaign, or the scheduler was lost (rows written so far
        are kept).
    KeyboardInterrupt
        Re-raised after a clean stop (futures cancelled, cluster closed, rows kept).
    """
    c = _resolve(campaign)
    if workers is not None and scheduler is not None:
        raise InputError("workers and scheduler: give one or the other, not both")
    if workers is not None and (isinstance(workers, bool) or workers < 0):
        raise InputError(f"workers: expected an integer >= 0 (got {workers!r})")
    out = Path(out_dir)
    fingerprint = campaign_fingerprint(c)
    if run_function is None:
        preflight(c)
    prepare_out_dir(c, out)
    t0 = time.perf_counter()
    total = c.n_runs
    if only is not None:
        todo = sorted({parse_run_id(c, str(i)) for i in only})
        skipped = 0
    else:
        done = done_run_ids(out)
        todo = [i for i, cell, enc in run_indices(c) if run_id(cell, enc) not in done]
        skipped = total - len(todo)
    n_workers = workers if workers is not None else max(1, min(os.cpu_count() or 1, len(todo)))
    tracker = _Tracker(total, len(todo), skipped, progress)
    tracker.report()
    if todo and (n_workers == 0 and scheduler is None):
        _serial(c, todo, fingerprint, run_function, out, tracker)
    elif todo:
        with _client(n_workers, scheduler) as client:
            if scheduler is not None:
                n_workers = max(1, sum(client.nthreads().values()))
            window = max(4, 2 * n_workers)
            _dask(client, c, todo, fingerprint, run_function, out, tracker, window)
    wall = time.perf_counter() - t0
    table = compact(out, fingerprint)
    n_have = table.num_rows
    results = out / "results.parquet"
    summary = report = None
    targets: tuple[int, int, int] | None = None
    if analyse and n_have == total:
        summary, report = write_analysis(c, table, out, figures=figures)
        if "avoider" in c.grid_factors or "avoider" in c.random_factors:
            met = [t["met"] for t in json.loads(summary.read_text("utf-8"))["safety"]["targets"]]
            targets = (met.count(True), met.count(False), met.count(None))
    return CampaignResult(
        name=c.campaign.name,
        out_dir=out,
        n_runs=total,
        n_skipped=skipped,
        n_ran=tracker.done,
        n_errors=tracker.failed,
        n_lost=tracker.lost,
        n_done=n_have,
        n_workers=n_workers,
        wall_time_s=wall,
        results_path=results,
        summary_path=summary,
        report_path=report,
        targets=targets,
    )
