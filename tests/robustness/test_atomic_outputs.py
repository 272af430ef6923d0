"""Outputs are atomic: a writer killed at any moment leaves the old file or the new one.

Two kinds of death: an exception raised in the middle of the write (monkeypatched), after
which no temporary file may be left either; and SIGKILL of a subprocess during a large
write, after which the destination must hold exactly the old or exactly the new content.
(SIGKILL leaves the temporary file behind: nothing can remove it; it is named
``.<name>.*.tmp`` so that it is never mistaken for a result.)
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from fewbeam import SonarGeometry
from fewbeam.errors import FileFormatError
from fewbeam.io import (
    Navigation,
    Provenance,
    RunLog,
    atomic_path,
    read_run_log,
    write_run_log,
    write_text_atomic,
)

pytestmark = pytest.mark.tools

KILLS = 3
WATCHDOG_S = 120.0  # against a child that never starts writing; not a speed requirement


class BoomError(RuntimeError):
    pass


def tiny_log(n_pings: int = 3, value: float = 60.0) -> RunLog:
    g = SonarGeometry.single_beam(n_bins=8)
    t = np.arange(n_pings) / 10
    prov = Provenance("0.1.0", "atomic test", "2025-01-01T00:00:00+00:00")
    return RunLog(g, t, Navigation(t), prov, level_db=np.full((n_pings, 1, 8), value))


def temporaries(directory: Path) -> list[Path]:
    return sorted(directory.glob(".*.tmp"))


# ----------------------------------------------------------------- exception
def _write_then_die(dest: Path, exc: type[BaseException]) -> None:
    with atomic_path(dest) as tmp:
        tmp.write_text("half of the new")
        raise exc


def test_atomic_path_exception_keeps_the_old_file(tmp_path: Path) -> None:
    dest = tmp_path / "out.txt"
    dest.write_text("old")
    with pytest.raises(BoomError):
        _write_then_die(dest, BoomError)
    assert dest.read_text() == "old"
    assert temporaries(tmp_path) == []


def test_atomic_path_exception_without_old_file_leaves_nothing(tmp_path: Path) -> None:
    dest = tmp_path / "out.txt"
    with pytest.raises(KeyboardInterrupt):
        _write_then_die(dest, KeyboardInterrupt)
    assert list(tmp_path.iterdir()) == []


def test_atomic_path_success_replaces(tmp_path: Path) -> None:
    dest = write_text_atomic(tmp_path / "out.txt", "old")
    write_text_atomic(dest, "new")
    assert dest.read_text() == "new"
    assert temporaries(tmp_path) == []


@pytest.mark.parametrize("exc", [BoomError, OSError, KeyboardInterrupt])
def test_write_run_log_killed_mid_write_keeps_the_old_log(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, exc: type[BaseException]
) -> None:
    import xarray as xr

    dest = write_run_log(tmp_path / "run.nc", tiny_log(value=50.0))
    old = dest.read_bytes()
    real = xr.Dataset.to_netcdf
    calls = {"n": 0}

    def dying(self: xr.Dataset, *args: object, **kwargs: object) -> object:
        calls["n"] += 1
        if calls["n"] == 3:  # two groups written, the third dies
            raise exc("killed mid-write")
        return real(self, *args, **kwargs)  # type: ignore[call-overload]

    monkeypatch.setattr(xr.Dataset, "to_netcdf", dying)
    expected: type[BaseException] = exc if exc is KeyboardInterrupt else FileFormatError
    with pytest.raises(expected):
        write_run_log(dest, tiny_log(value=70.0))
    assert calls["n"] == 3
    assert dest.read_bytes() == old
    assert temporaries(tmp_path) == []
    back = read_run_log(dest).level_db
    assert back is not None
    assert (back == 50.0).all()


def test_save_figure_killed_mid_write_keeps_the_old_png(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from matplotlib.figure import Figure

    from fewbeam.plots import save_figure

    fig = Figure()
    fig.add_subplot(1, 1, 1).plot([0, 1], [0, 1])
    dest = save_figure(fig, tmp_path / "fig.png")
    old = dest.read_bytes()
    assert old.startswith(b"\x89PNG")

    def dying(self: Figure, fname: object, **kwargs: object) -> None:
        Path(str(fname)).write_bytes(b"\x89PNG half a picture")
        raise BoomError("killed mid-write")

    monkeypatch.setattr(Figure, "savefig", dying)
    fig2 = Figure()
    fig2.add_subplot(1, 1, 1).plot([0, 1], [1, 0])
    with pytest.raises(BoomError):
        save_figure(fig2, dest)
    assert dest.read_bytes() == old
    assert temporaries(tmp_path) == []


# ------------------------------------------------------------------- SIGKILL
CHILD = {
    "text": """
        from fewbeam.io import atomic_path
        with atomic_path(DEST) as tmp:
            with open(tmp, "wb") as f:
                for _ in range(160):
                    f.write(b"n" * (1 << 18))  # 40 MiB in 256 KiB pieces
                    f.flush()
    """,
    "run log": """
        import numpy as np
        from fewbeam import SonarGeometry
        from fewbeam.io import Navigation, Provenance, RunLog, write_run_log
        g = SonarGeometry.paper_9beam()
        n = 1500
        t = np.arange(n) / 10
        prov = Provenance("0.1.0", "new", "2025-01-01T00:00:00+00:00")
        level = np.full((n, g.n_beams, g.n_bins), 70.0)
        write_run_log(DEST, RunLog(g, t, Navigation(t), prov, level_db=level))
    """,
}


def _kill_during_write(kind: str, dest: Path, delay_s: float) -> bool:
    """Start a writer, SIGKILL it ``delay_s`` after its temporary file appears.

    Returns whether it died before the rename (its temporary file is left behind).
    """
    code = f"DEST = {str(dest)!r}\n" + textwrap.dedent(CHILD[kind])
    before = set(temporaries(dest.parent))
    child = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + WATCHDOG_S
    try:
        while not set(temporaries(dest.parent)) - before and child.poll() is None:
            assert time.monotonic() < deadline, "the writer never started"
            time.sleep(0.002)
        time.sleep(delay_s)
        os.kill(child.pid, signal.SIGKILL)
    finally:
        child.wait()
    left = set(temporaries(dest.parent)) - before
    for tmp in left:  # what SIGKILL leaves; the caller checks the destination
        tmp.unlink()
    return bool(left)


@pytest.mark.parametrize("kind", list(CHILD))
def test_sigkill_during_a_large_write_leaves_old_or_new(tmp_path: Path, kind: str) -> None:
    dest = tmp_path / ("out.bin" if kind == "text" else "run.nc")
    if kind == "text":
        dest.write_bytes(b"old")
    else:
        write_run_log(dest, tiny_log(value=50.0))
    old = dest.read_bytes()
    mid_write = 0
    for k in range(KILLS):
        mid_write += _kill_during_write(kind, dest, delay_s=0.02 * k)
        data = dest.read_bytes()
        if data == old:
            continue
        # Not the old file: then the complete new one, never half of it.
        if kind == "text":
            assert data == b"n" * (160 << 18)
        else:
            back = read_run_log(dest)
            assert back.n_pings == 1500
            assert back.level_db is not None
            assert (back.level_db == 70.0).all()
        old = data
    assert mid_write > 0  # at least one kill landed in the middle of the write


def test_outputs_take_the_users_file_mode_not_a_temporary_files(tmp_path: Path) -> None:
    """Issue 15: outputs were created 0600 (mkstemp's mode); they honour the umask now."""
    import stat

    from fewbeam.io import default_file_mode

    mask = os.umask(0o022)  # read the umask without changing it
    os.umask(mask)
    assert default_file_mode() == 0o666 & ~mask
    text = write_text_atomic(tmp_path / "summary.json", "{}")
    assert stat.S_IMODE(text.stat().st_mode) == 0o666 & ~mask
    log = write_run_log(tmp_path / "run.nc", tiny_log())
    assert stat.S_IMODE(log.stat().st_mode) == 0o666 & ~mask


def test_an_exported_bag_takes_the_users_modes_and_a_failed_one_leaves_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Bags go through atomic_directory: the directory and its files as the user's own."""
    import stat

    from fewbeam.io import _bag_export, export_bag

    mask = os.umask(0o022)
    os.umask(mask)
    bag = export_bag(tiny_log(), tmp_path / "run_bag")
    assert stat.S_IMODE(bag.stat().st_mode) == 0o777 & ~mask
    for f in bag.iterdir():
        assert stat.S_IMODE(f.stat().st_mode) == 0o666 & ~mask, f.name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run_bag"]

    def die(*_: object, **__: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(_bag_export, "_write_all", die)
    with pytest.raises(FileFormatError, match="cannot write bag: disk full"):
        export_bag(tiny_log(), tmp_path / "other_bag")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run_bag"]
