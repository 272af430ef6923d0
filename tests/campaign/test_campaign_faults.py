"""Kill a worker, kill the scheduler, kill the whole command, press Ctrl-C: re-running
completes every run exactly once, and the rows equal those of an undisturbed campaign."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from typing import BinaryIO

import pytest
from campaign_helpers import (
    HERE,
    DieOnce,
    InterruptAfter,
    rows_without_wall_time,
    slow_toy_run,
    toy_campaign,
    toy_run,
)

from fewbeam.campaign import CampaignProgress, read_results, run_campaign

pytestmark = pytest.mark.tools

N_ENC = 10  # 2 layouts → 20 runs


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, object]]:
    out = tmp_path_factory.mktemp("ref")
    run_campaign(toy_campaign(n_enc=N_ENC), out, workers=0, run_function=toy_run, analyse=False)
    return rows_without_wall_time(read_results(out))


def _exactly_once(out: Path, reference: list[dict[str, object]]) -> None:
    table = read_results(out)
    ids = table.column("run_id").to_pylist()
    assert len(ids) == len(set(ids)) == 2 * N_ENC
    assert rows_without_wall_time(table) == reference
    assert not list((out / "runs").glob("*.parquet"))


def _run_files(out: Path) -> int:
    return len(list((out / "runs").glob("*.parquet"))) if (out / "runs").is_dir() else 0


def test_ctrl_c_in_a_serial_run_keeps_rows_and_resumes(tmp_path: Path, reference: list) -> None:
    c = toy_campaign(n_enc=N_ENC)
    with pytest.raises(KeyboardInterrupt):
        run_campaign(c, tmp_path, workers=0, run_function=InterruptAfter(7), analyse=False)
    assert _run_files(tmp_path) == 7
    result = run_campaign(c, tmp_path, workers=0, run_function=toy_run, analyse=False)
    assert (result.n_skipped, result.n_ran) == (7, 13)
    _exactly_once(tmp_path, reference)


def test_ctrl_c_on_a_local_cluster_stops_cleanly(tmp_path: Path, reference: list) -> None:
    c = toy_campaign(n_enc=N_ENC)
    seen: list[CampaignProgress] = []

    def progress(p: CampaignProgress) -> None:
        seen.append(p)
        if p.done >= 5:
            raise KeyboardInterrupt  # what Ctrl-C raises in the driver's main thread

    with pytest.raises(KeyboardInterrupt):
        run_campaign(
            c, tmp_path, workers=2, run_function=slow_toy_run, progress=progress, analyse=False
        )
    written = _run_files(tmp_path)
    assert 5 <= written < 2 * N_ENC
    assert seen[0].done == 0
    assert seen[0].todo == 2 * N_ENC
    result = run_campaign(c, tmp_path, workers=0, run_function=toy_run, analyse=False)
    assert result.n_skipped == written
    _exactly_once(tmp_path, reference)


def test_a_killed_worker_loses_no_run(tmp_path: Path, reference: list) -> None:
    c = toy_campaign(n_enc=N_ENC)
    marker = tmp_path / "died"
    out = tmp_path / "out"
    first = run_campaign(c, out, workers=2, run_function=DieOnce(6, str(marker)), analyse=False)
    assert marker.exists()  # the worker running run 6 did die
    if not first.complete:  # Dask gave up on the run (KilledWorker): it has no row
        assert first.n_lost >= 1
        run_campaign(c, out, workers=0, run_function=toy_run, analyse=False)
    _exactly_once(out, reference)


_DRIVER = """
import sys
sys.path.insert(0, {here!r})
from campaign_helpers import slow_toy_run, toy_campaign
from fewbeam.campaign import run_campaign
run_campaign(toy_campaign(n_enc={n}), {out!r}, workers={workers}, scheduler={scheduler!r},
             run_function=slow_toy_run, analyse=False)
"""


def _driver(
    out: Path, workers: int | None, scheduler: str | None, stderr: BinaryIO | None = None
) -> subprocess.Popen[bytes]:
    code = textwrap.dedent(
        _DRIVER.format(here=str(HERE), n=N_ENC, out=str(out), workers=workers, scheduler=scheduler)
    )
    return subprocess.Popen(
        [sys.executable, "-c", code],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL if stderr is None else stderr,
    )


def _wait_for_rows(out: Path, n: int, proc: subprocess.Popen[bytes], timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while _run_files(out) < n:
        assert proc.poll() is None, "the campaign ended before it could be killed"
        assert time.monotonic() < deadline, "no rows appeared in time"
        time.sleep(0.05)


@pytest.mark.slow
def test_sigkill_of_the_whole_command_then_rerun(tmp_path: Path, reference: list) -> None:
    out = tmp_path / "out"
    proc = _driver(out, workers=2, scheduler=None)
    try:
        _wait_for_rows(out, 3, proc, timeout_s=90)
        os.killpg(proc.pid, signal.SIGKILL)  # driver, cluster and workers at once
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    written = _run_files(out)
    assert 3 <= written < 2 * N_ENC
    result = run_campaign(
        toy_campaign(n_enc=N_ENC), out, workers=0, run_function=toy_run, analyse=False
    )
    assert result.n_skipped == written
    _exactly_once(out, reference)


def _start(args: list[str]) -> subprocess.Popen[bytes]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(HERE), env.get("PYTHONPATH")) if p)
    return subprocess.Popen(
        args,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
    )


@pytest.mark.slow
def test_a_killed_scheduler_then_rerun(tmp_path: Path, reference: list) -> None:
    dask = shutil.which("dask", path=str(Path(sys.executable).parent))
    if dask is None:
        pytest.skip("the dask command is not installed beside this Python")
    sched_file = tmp_path / "scheduler.json"
    scheduler = _start(
        [dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
         "--scheduler-file", str(sched_file)]
    )  # fmt: skip
    worker = None
    proc = None
    out = tmp_path / "out"
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists() or not sched_file.read_text(encoding="utf-8").strip():
            assert time.monotonic() < deadline, "the scheduler did not start"
            time.sleep(0.1)
        import json

        address = json.loads(sched_file.read_text(encoding="utf-8"))["address"]
        worker = _start(
            [dask, "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard"]
        )
        log = tmp_path / "driver.log"
        with log.open("wb") as err:
            proc = _driver(out, workers=None, scheduler=address, stderr=err)
        _wait_for_rows(out, 3, proc, timeout_s=90)
        os.killpg(scheduler.pid, signal.SIGKILL)
        code = proc.wait(timeout=120)
        assert code != 0  # the driver reported the lost scheduler instead of hanging
        assert "CampaignError: lost the Dask scheduler" in log.read_text(encoding="utf-8")
    finally:
        for p in (proc, worker, scheduler):
            if p is not None and p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=30)
    written = _run_files(out)
    assert 3 <= written < 2 * N_ENC
    run_campaign(toy_campaign(n_enc=N_ENC), out, workers=0, run_function=toy_run, analyse=False)
    _exactly_once(out, reference)
