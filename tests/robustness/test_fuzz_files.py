"""Fuzzing the file readers with mutated run logs and bags (issue 8).

A small valid run log is written as NetCDF4 and as ROS 2 bags (sqlite3 and MCAP) with
``fewbeam.io``; copies are mutated with a seeded generator (truncated at random offsets,
random bytes flipped, blocks zeroed; groups, variables, dimensions and attributes deleted,
renamed or given wrong contents through netCDF4; bag metadata damaged) and read back.
Every read must either return a :class:`~fewbeam.io.RunLog` or raise
:class:`~fewbeam.errors.FileFormatError` whose message names the file (no other exception,
no hang); a bag cut short must keep what was read before the cut, bit for bit.

Known limitation: libhdf5 can loop for ever, inside its C code, while opening a file whose
global heap collection (``GCOL``: variable-length strings, dimension references) was
zeroed; no Python-level watchdog can interrupt that. The byte mutations of the NetCDF file
therefore read each copy in a forked child killed after ``HANG_LIMIT_S``: a hang fails the
test unless the mutated bytes overlap a global heap, where it is counted as
``netcdf: libhdf5 hang (zeroed global heap)``. Measured 2026-12-18 with HDF5 2.2.0 /
netCDF-C 4.10.1: 7 of 1440 zeroed-block copies of the layout-1.0 log hang so, all on the heap.

The module-level ``OUTCOMES`` counter is printed at the end (``pytest -s``); the figures in
``docs/robustness.md`` come from such a run.
"""

from __future__ import annotations

import contextlib
import json
import multiprocessing
import os
import re
import shutil
import signal
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from fewbeam import SonarGeometry
from fewbeam.avoider import HealthFlag
from fewbeam.errors import FileFormatError
from fewbeam.io import (
    Avoidance,
    BagReadError,
    Environment,
    Navigation,
    Provenance,
    RunLog,
    Truth,
    export_bag,
    import_bag,
    read_run_log,
    write_run_log,
)

pytestmark = pytest.mark.tools

N_PINGS = 8
ACTIONS = ("straight", "left", "right", "up", "down")
HANG_LIMIT_S = 30  # a watchdog against hangs, not a speed requirement
OUTCOMES: Counter[str] = Counter()


@pytest.fixture(scope="module", autouse=True)
def outcomes() -> Iterator[Counter[str]]:
    yield OUTCOMES
    print("\nfuzz files: " + ", ".join(f"{k}={v}" for k, v in sorted(OUTCOMES.items())))


def small_log(seed: int = 7) -> RunLog:
    """Eight pings of a five-beam sonar, every part filled (float32-exact levels)."""
    rng = np.random.default_rng(seed)
    g = SonarGeometry.cross(3, n_bins=40)
    t = np.arange(1, N_PINGS + 1) / 10
    level = rng.integers(200, 400, size=(N_PINGS, g.n_beams, g.n_bins)) / 4.0
    level[2, 1, 5:9] = np.nan
    n_nav = 2 * N_PINGS + 1
    t_nav = np.arange(n_nav) / 20
    nav = Navigation(
        t_nav,
        north_m=rng.normal(0, 5, n_nav),
        east_m=rng.normal(0, 5, n_nav),
        depth_m=rng.uniform(1, 5, n_nav),
        heading_rad=rng.uniform(-3, 3, n_nav),
        speed_mps=rng.uniform(1, 2, n_nav),
        yaw_rate_rps=rng.normal(0, 0.1, n_nav),
    )
    loss = rng.uniform(0, 5, (N_PINGS, len(ACTIONS)))
    best = tuple(ACTIONS[int(i)] for i in np.argmin(loss, axis=1))
    avoidance = Avoidance(
        ACTIONS,
        ("", *best[1:]),
        rng.uniform(size=N_PINGS) < 0.3,
        best,
        rng.uniform(0, 1, (N_PINGS, len(ACTIONS))),
        loss,
        rng.integers(0, 1 << 10, N_PINGS).astype(np.uint32),
        tuple(f.name for f in HealthFlag if f and f.name),
        json.dumps({"sensitivity_db": 7.0}),
    )
    truth = Truth(
        ("sphere",),
        ("sphere",),
        rng.normal(0, 10, (N_PINGS, 1, 3)),
        rng.uniform(1, 20, N_PINGS),
        rng.uniform(1, 20, (N_PINGS, 1)),
    )
    prov = Provenance(
        "0.1.0", "robustness fuzz", "2025-01-01T00:00:00+00:00", json.dumps({"a": 1}), 42
    )
    env = Environment(1480.0, 0.05, 12.0, 0.0, 200e3)
    return RunLog(g, t, nav, prov, level_db=level, environment=env, avoidance=avoidance,
                  truth=truth)  # fmt: skip


@contextlib.contextmanager
def watchdog(what: str) -> Iterator[None]:
    """Fail (instead of hanging for ever) when a read takes longer than HANG_LIMIT_S."""

    def alarm(signum: int, frame: object) -> None:
        raise AssertionError(f"reading {what} hung for {HANG_LIMIT_S} s")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, HANG_LIMIT_S)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


# ----------------------------------------------------------------- byte mutations
def truncate(data: bytes, rng: np.random.Generator) -> bytes:
    return data[: int(rng.integers(0, len(data)))]


def flip(data: bytes, rng: np.random.Generator) -> bytes:
    b = bytearray(data)
    for pos in rng.integers(0, len(b), int(rng.integers(1, 17))):
        b[pos] ^= int(rng.integers(1, 256))
    return bytes(b)


def zero_block(data: bytes, rng: np.random.Generator) -> bytes:
    b = bytearray(data)
    size = int(rng.integers(64, 4097))
    start = int(rng.integers(0, len(b)))
    b[start : start + size] = bytes(len(b[start : start + size]))
    return bytes(b)


BYTE_MUTATIONS: dict[str, tuple[Callable[[bytes, np.random.Generator], bytes], int]] = {
    "truncated": (truncate, 40),
    "bytes flipped": (flip, 50),
    "block zeroed": (zero_block, 30),
}


def expect_log_or_error(read: Callable[[], RunLog], path: Path, kind: str) -> RunLog | None:
    """The contract: a RunLog, or a FileFormatError naming the file. Counts the outcome."""
    OUTCOMES["files mutated"] += 1
    error: FileFormatError | None = None
    with watchdog(str(path)):
        try:
            log = read()
        except FileFormatError as exc:
            error = exc
    if error is not None:
        assert str(path) in str(error), str(error)
        OUTCOMES[f"{kind}: FileFormatError"] += 1
        if isinstance(error, BagReadError) and error.partial is not None:
            OUTCOMES[f"{kind}: partial kept"] += 1
        return None
    assert isinstance(log, RunLog)
    OUTCOMES[f"{kind}: read"] += 1
    return log


# ------------------------------------------------------------------------- NetCDF
@pytest.fixture(scope="module")
def netcdf_bytes(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    path = write_run_log(tmp_path_factory.mktemp("nc") / "run.nc", small_log())
    return path.read_bytes()


def _read_in_child(path: Path) -> None:
    """Exit 0: a RunLog; 1: a FileFormatError naming the file; 2: anything else."""
    try:
        log = read_run_log(path)
    except FileFormatError as exc:
        os._exit(1 if str(path) in str(exc) else 2)
    except BaseException:
        os._exit(2)
    os._exit(0 if isinstance(log, RunLog) else 2)


def _global_heaps(data: bytes) -> list[tuple[int, int]]:
    """Byte ranges of the HDF5 global heap collections (signature ``GCOL``, size at +8)."""
    return [
        (m.start(), m.start() + int.from_bytes(data[m.start() + 8 : m.start() + 16], "little"))
        for m in re.finditer(b"GCOL", data)
    ]


@pytest.mark.parametrize("mutation", list(BYTE_MUTATIONS))
def test_netcdf_byte_mutations(netcdf_bytes: bytes, tmp_path: Path, mutation: str) -> None:
    func, n = BYTE_MUTATIONS[mutation]
    rng = np.random.default_rng(sum(map(ord, mutation)))
    heaps = _global_heaps(netcdf_bytes)
    ctx = multiprocessing.get_context("fork")
    errors = 0
    for k in range(n):
        path = tmp_path / f"run_{k}.nc"
        mutated = func(netcdf_bytes, rng)
        path.write_bytes(mutated)
        OUTCOMES["files mutated"] += 1
        child = ctx.Process(target=_read_in_child, args=(path,))
        child.start()
        child.join(HANG_LIMIT_S)
        if child.is_alive():
            child.kill()
            child.join()
            changed = [
                i
                for i in range(min(len(mutated), len(netcdf_bytes)))
                if mutated[i] != netcdf_bytes[i]
            ]
            on_heap = bool(changed) and any(
                lo < changed[-1] + 1 and changed[0] < hi for lo, hi in heaps
            )
            assert on_heap, f"reading {path} hung for {HANG_LIMIT_S} s"
            OUTCOMES["netcdf: libhdf5 hang (zeroed global heap)"] += 1
            continue
        assert child.exitcode in (0, 1), f"reading {path}: exit code {child.exitcode}"
        OUTCOMES["netcdf: read" if child.exitcode == 0 else "netcdf: FileFormatError"] += 1
        errors += child.exitcode == 1
    assert errors > 0  # the mutations do reach the reader's error paths


def _nc(path: Path, edit: Callable[[Any], None]) -> None:
    import netCDF4

    with netCDF4.Dataset(path, "a") as nc:
        edit(nc)


def _replace_var(grp: Any, name: str, dims: tuple[str, ...], values: Any) -> None:
    grp.renameVariable(name, name + "_old")
    var = grp.createVariable(name, np.asarray(values).dtype, dims)
    var[...] = values


BEAM = "Sonar/Beam_group1"
STRUCTURAL: dict[str, Callable[[Any], None]] = {
    "group Sonar renamed": lambda nc: nc.renameGroup("Sonar", "Sonar2"),
    "group Platform renamed": lambda nc: nc.renameGroup("Platform", "Nav"),
    "group Avoidance renamed": lambda nc: nc.renameGroup("Avoidance", "X"),
    "group Provenance renamed": lambda nc: nc.renameGroup("Provenance", "X"),
    **{
        f"{BEAM} variable {v} removed": (lambda nc, v=v: nc[BEAM].renameVariable(v, v + "_gone"))
        for v in (
            "echo_level_db",
            "echo_range",
            "ping_time",
            "beam",
            "beamwidth_azimuth",
            "beam_azimuth",
            "beam_fans",
        )
    },
    **{
        f"Avoidance variable {v} removed": (
            lambda nc, v=v: nc["Avoidance"].renameVariable(v, v + "_gone")
        )
        for v in ("health", "commanded_action", "collision_probability", "action")
    },
    "Platform variable time1 removed": lambda nc: nc["Platform"].renameVariable("time1", "t"),
    "Truth variable clearance removed": lambda nc: nc["Truth"].renameVariable("clearance", "c"),
    "dimension range_sample renamed": lambda nc: nc[BEAM].renameDimension("range_sample", "r"),
    "dimension beam renamed": lambda nc: nc[BEAM].renameDimension("beam", "b"),
    "dimension time1 renamed": lambda nc: nc["Platform"].renameDimension("time1", "t"),
    "echo levels transposed": lambda nc: _replace_var(
        nc[BEAM],
        "echo_level_db",
        ("beam", "ping_time", "range_sample"),
        np.swapaxes(nc[BEAM]["echo_level_db"][...], 0, 1),
    ),
    "echo levels lose a dimension": lambda nc: _replace_var(
        nc[BEAM], "echo_level_db", ("ping_time", "range_sample"), np.zeros((N_PINGS, 40))
    ),
    "echo_range made NaN": lambda nc: nc[BEAM]["echo_range"].__setitem__(..., np.nan),
    "beam widths negative": lambda nc: nc[BEAM]["beamwidth_azimuth"].__setitem__(..., -0.1),
    "ping_time made NaN": lambda nc: nc[BEAM]["ping_time"].__setitem__(0, np.nan),
    "ping_time not increasing": lambda nc: nc[BEAM]["ping_time"].__setitem__(..., 1.0),
    "action code out of range": lambda nc: nc["Avoidance"]["commanded_action"].__setitem__(..., 99),
    "attribute max_range_m is text": lambda nc: nc[BEAM].setncattr("max_range_m", "far"),
    "attribute ping_interval_s negative": lambda nc: nc[BEAM].setncattr("ping_interval_s", -1.0),
    "attribute contour_db NaN": lambda nc: nc[BEAM].setncattr("contour_db", np.nan),
    "attribute max_range_m removed": lambda nc: nc[BEAM].delncattr("max_range_m"),
    "health flag names not JSON": lambda nc: nc["Avoidance"].setncattr(
        "health_flag_names_json", "{not json"
    ),
    "seed not an integer": lambda nc: nc["Provenance"].setncattr("seed", "forty-two"),
    "beam names duplicated": lambda nc: nc[BEAM]["beam"].__setitem__(..., np.array(["C"] * 5)),
}


@pytest.mark.parametrize("name", list(STRUCTURAL))
def test_netcdf_structural_mutations(netcdf_bytes: bytes, tmp_path: Path, name: str) -> None:
    path = tmp_path / "run.nc"
    path.write_bytes(netcdf_bytes)
    _nc(path, STRUCTURAL[name])
    expect_log_or_error(lambda: read_run_log(path), path, "netcdf")


@pytest.mark.parametrize(
    "content", [b"", b"CDF\x01garbage", b"\x89HDF\r\n\x1a\n" + bytes(100), b"not a file"]
)
def test_netcdf_not_a_run_log(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "run.nc"
    path.write_bytes(content)
    assert expect_log_or_error(lambda: read_run_log(path), path, "netcdf") is None


# --------------------------------------------------------------------------- bags
@pytest.fixture(scope="module", params=["sqlite3", "mcap"])
def bag(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return export_bag(small_log(), tmp_path_factory.mktemp("bag") / "bag", request.param)


def _storage(bag: Path) -> Path:
    (f,) = [*bag.glob("*.db3"), *bag.glob("*.mcap")]
    return f


def _is_prefix(part: RunLog, full: RunLog) -> bool:
    n = part.n_pings
    assert part.level_db is not None
    assert full.level_db is not None
    return bool(
        n <= full.n_pings
        and np.array_equal(part.ping_time_s, full.ping_time_s[:n])
        and np.array_equal(part.level_db, full.level_db[:n], equal_nan=True)
    )


@pytest.mark.parametrize("mutation", list(BYTE_MUTATIONS))
def test_bag_byte_mutations(bag: Path, tmp_path: Path, mutation: str) -> None:
    func, n = BYTE_MUTATIONS[mutation]
    storage = _storage(bag)
    kind = storage.suffix.lstrip(".")
    original = import_bag(bag)
    data = storage.read_bytes()
    rng = np.random.default_rng(sum(map(ord, mutation + kind)))
    kept_pings = 0
    for k in range(n):
        copy = tmp_path / f"bag_{k}"
        shutil.copytree(bag, copy)
        _storage(copy).write_bytes(func(data, rng))
        log = expect_log_or_error(lambda c=copy: import_bag(c, on_error="keep"), copy, kind)
        if log is not None and mutation == "truncated":
            # What was read before the cut is kept, unchanged.
            assert _is_prefix(log, original)
            kept_pings += log.n_pings
            if log.n_pings < original.n_pings:
                assert any("stopped at" in note for note in log.provenance.notes)
        if mutation == "truncated":  # the same file with on_error="raise"
            raised: FileFormatError | None = None
            try:
                import_bag(copy)
            except FileFormatError as exc:
                raised = exc
            if isinstance(raised, BagReadError) and raised.partial is not None:
                OUTCOMES[f"{kind}: BagReadError.partial kept (raise)"] += 1
                assert _is_prefix(raised.partial, original)
                assert raised.position is not None
                assert raised.position in str(raised)
    OUTCOMES[f"{kind}: pings kept after truncation"] += kept_pings
    if mutation == "truncated" and kind == "mcap":
        assert kept_pings > 0  # a cut MCAP file still gives its first messages


METADATA: dict[str, Callable[[Path], None]] = {
    "metadata.yaml removed": lambda p: p.unlink(),
    "metadata.yaml truncated": lambda p: p.write_bytes(p.read_bytes()[:100]),
    "metadata.yaml garbage": lambda p: p.write_text("rosbag2_bagfile_information: [1, {"),
    "metadata.yaml empty": lambda p: p.write_text(""),
}


@pytest.mark.parametrize("name", list(METADATA))
def test_bag_metadata_mutations(bag: Path, tmp_path: Path, name: str) -> None:
    copy = tmp_path / "bag"
    shutil.copytree(bag, copy)
    METADATA[name](copy / "metadata.yaml")
    expect_log_or_error(lambda: import_bag(copy, on_error="keep"), copy, "bag metadata")


def test_bag_storage_file_removed(bag: Path, tmp_path: Path) -> None:
    copy = tmp_path / "bag"
    shutil.copytree(bag, copy)
    _storage(copy).unlink()
    assert expect_log_or_error(lambda: import_bag(copy), copy, "bag metadata") is None
