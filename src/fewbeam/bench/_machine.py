"""The machine the benchmark ran on, and the import times of fewbeam in fresh interpreters."""

from __future__ import annotations

import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from fewbeam.bench._base import check

__all__ = ["bench_imports", "machine_info"]


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _blas() -> Any:
    try:
        from threadpoolctl import threadpool_info  # type: ignore[import-not-found,unused-ignore]

        return [
            {k: v for k, v in d.items() if k in ("internal_api", "version", "num_threads")}
            for d in threadpool_info()
        ]
    except ImportError:
        pass
    try:
        cfg: Any = np.show_config(mode="dicts")  # type: ignore[call-arg,func-returns-value,unused-ignore]
        deps: Any = cfg.get("Build Dependencies", {}) if isinstance(cfg, dict) else {}
        return {k: deps.get(k, {}).get("name") for k in ("blas", "lapack")}
    except TypeError:  # numpy < 1.25 has no mode argument
        return "unknown (numpy.show_config prints it)"


def machine_info() -> dict[str, Any]:
    """CPU model, cores, load average, Python, numpy, scipy and BLAS of this machine."""
    import scipy

    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:
        affinity = os.cpu_count() or 1
    load = os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3
    return {
        "cpu_model": _cpu_model(),
        "logical_cores": os.cpu_count(),
        "usable_cores": affinity,
        "load_average_1_5_15": [round(x, 2) for x in load],
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "blas": _blas(),
    }


def _import_time_s(statement: str, repeats: int) -> dict[str, float]:
    """Wall time of ``python -c statement`` minus that of ``python -c pass`` (min of repeats)."""

    def run(code: str) -> float:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
        return time.perf_counter() - t0

    base = min(run("pass") for _ in range(repeats))
    times = [run(statement) for _ in range(repeats)]
    return {"first_s": times[0] - base, "min_s": min(times) - base, "interpreter_s": base}


_CORE_CHECK = (
    "import sys, fewbeam; "
    "bad = sorted(m for m in sys.modules if m.split('.')[0] in "
    "('xarray', 'netCDF4', 'matplotlib', 'dask', 'pyarrow', 'rosbags', 'pydantic', 'typer')); "
    "print(','.join(bad))"
)
_ALL = (
    "import fewbeam, fewbeam.simulate, fewbeam.world, fewbeam.vehicle, fewbeam.scenario, "
    "fewbeam.io, fewbeam.replay, fewbeam.plots, fewbeam.cli"
)


def _importtime_s(module: str, repeats: int) -> float:
    """``python -X importtime``'s cumulative time of ``module`` (s), min over repeats."""
    best = math.inf
    for _ in range(repeats):
        out = subprocess.run(
            [sys.executable, "-X", "importtime", "-c", f"import {module}"],
            check=True,
            capture_output=True,
            text=True,
        )
        for line in out.stderr.splitlines():
            parts = line.split("|")
            if len(parts) == 3 and parts[2].strip() == module:
                best = min(best, int(parts[1]) * 1e-6)
    return best


def bench_imports(repeats: int) -> dict[str, Any]:
    """Cold import of the onboard core and of the whole toolkit, in fresh interpreters."""
    out = subprocess.run(
        [sys.executable, "-c", _CORE_CHECK], check=True, capture_output=True, text=True
    )
    heavy = out.stdout.strip()
    check(heavy == "", f"import fewbeam loads non-core packages: {heavy}")
    core = _import_time_s("import fewbeam", repeats)
    everything = _import_time_s(_ALL, repeats)
    return {
        "onboard_core": core["min_s"],
        "fewbeam_all": everything["min_s"],
        "onboard_core_importtime_s": _importtime_s("fewbeam", repeats),
        "onboard_core_first_s": core["first_s"],
        "fewbeam_all_first_s": everything["first_s"],
        "interpreter_start_s": core["interpreter_s"],
        "repeats": repeats,
        "note": "seconds beyond a bare interpreter start; min over repeats",
    }
