"""``fewbeam replay``: read a run log or a ROS 2 bag, replay it, write the summary and figures."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fewbeam import __version__
from fewbeam._files import write_json_atomic
from fewbeam.errors import InputError
from fewbeam.io import RunLog, import_bag, read_run_log
from fewbeam.replay._core import Progress, ReplayResult, replay_log
from fewbeam.replay._settings import ReplaySetting, parse_sets

__all__ = [
    "DEFAULT_SENSITIVITIES_DB",
    "load_recording",
    "replay",
    "replay_command",
    "replay_summary",
]

#: The paper's three sensitivities (dB): high, medium and low.
DEFAULT_SENSITIVITIES_DB: tuple[float, ...] = (4.0, 7.0, 10.0)
_BAG_SUFFIXES = (".db3", ".mcap")


def _is_bag(path: Path) -> bool:
    if path.is_dir():
        return (path / "metadata.yaml").exists() or any(
            p.suffix in _BAG_SUFFIXES for p in path.iterdir()
        )
    return path.suffix in _BAG_SUFFIXES


def load_recording(path: str | os.PathLike[str]) -> RunLog:
    """A run log from a NetCDF file or a ROS 2 bag (a directory with ``metadata.yaml``, or a
    ``.db3`` / ``.mcap`` file).

    Raises
    ------
    InputError
        The path does not exist.
    FileFormatError
        The file is not a readable run log or bag (from :mod:`fewbeam.io`).
    """
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such run log or bag")
    return import_bag(p) if _is_bag(p) else read_run_log(p)


def replay_summary(result: ReplayResult, source: str, planner: bool = False) -> dict[str, Any]:
    """The JSON summary of a replay (``docs/replay.md``): one entry per setting, plus the
    recorded run's own entry first when the log has decisions; ``planner`` records whether
    the path planner was kept (:func:`~fewbeam.replay.replay_log`)."""
    log = result.log
    entries: list[dict[str, Any]] = []
    if result.recorded_metrics is not None:
        entries.append({**result.recorded_metrics, "snapshot_beams": None})  # no map recorded
    for r in result.results:
        beams = result.snapshot_beams(r)
        entries.append({**r.metrics, "snapshot_beams": beams})
    return {
        "source": source,
        "fewbeam_version": __version__,
        "recorded_source": log.provenance.source,
        "n_pings": log.n_pings,
        "duration_s": round(log.n_pings * log.geometry.ping_interval_s, 6),
        "has_truth": result.truth is not None,
        "planner": planner,
        "corridor_half_width_m": None
        if result.truth is None
        else result.truth.corridor_half_width_m,
        "snapshot_time_s": result.snapshot_time_s,
        "snapshot_target_range_m": None
        if result.snapshot_target_range_m is None
        else round(result.snapshot_target_range_m, 3),
        "entries": entries,
    }


def replay(
    path: str | os.PathLike[str],
    sensitivities: Sequence[float] = DEFAULT_SENSITIVITIES_DB,
    sets: Sequence[str] | Mapping[str, Any] = (),
    out_dir: str | os.PathLike[str] = "replay",
    *,
    extra_settings: Sequence[ReplaySetting] = (),
    figures: bool = True,
    snapshot_time_s: float | None = None,
    progress: Progress | None = None,
    planner: bool = False,
) -> dict[str, Any]:
    """Replay a run log or bag at each sensitivity; write ``summary.json`` and figures.

    Parameters
    ----------
    path
        A NetCDF run log or a ROS 2 bag.
    sensitivities
        Δ values (dB), one setting each; the overrides ``sets`` apply to all.
    sets
        ``key=value`` strings (TOML values) or an already parsed mapping of avoider
        overrides.
    out_dir
        Directory for ``summary.json`` and the PNG figures (created).
    extra_settings
        More settings to replay beside the sensitivities.
    figures
        Write the figures.
    snapshot_time_s, progress, planner
        As :func:`replay_log` (``planner``: keep the path planner; default purely
        reactive).

    Returns
    -------
    dict
        The summary written to ``summary.json`` (its ``figures`` lists the PNG files).

    Raises
    ------
    InputError
        No setting at all, or the path does not exist.
    ConfigError
        A malformed or unknown override.
    """
    overrides = parse_sets(sets) if not isinstance(sets, Mapping) else dict(sets)
    settings = [ReplaySetting(float(s), overrides) for s in sensitivities]
    if any("boat_noise_rejection" in e.overrides for e in extra_settings) and (
        "boat_noise_rejection" not in overrides
    ):
        # Beside rejection variants, the plain settings are the ones without it (whatever
        # the recorded run used), so that the summary shows what rejection changes.
        settings = [
            ReplaySetting(s.sensitivity_db, {**s.overrides, "boat_noise_rejection": False},
                          label=s.name)
            for s in settings
        ]  # fmt: skip
    settings += list(extra_settings)
    if not settings:
        raise InputError("replay: give at least one sensitivity or setting")
    log = load_recording(path)
    result = replay_log(
        log, settings, snapshot_time_s=snapshot_time_s, progress=progress, planner=planner
    )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names: list[str] = []
    if figures:
        from fewbeam.plots._replay import replay_figures

        names = replay_figures(result, out)
    summary = replay_summary(result, str(path), planner)
    summary["figures"] = names
    write_json_atomic(out / "summary.json", summary)
    return summary


def replay_command(
    path: str | os.PathLike[str],
    sensitivities: Sequence[float] | None,
    sets: Sequence[str],
    out_dir: str | os.PathLike[str],
    *,
    boat_noise_rejection: bool = False,
    adaptive_sensitivity: bool = False,
    figures: bool = True,
    progress: Progress | None = None,
    planner: bool = False,
) -> dict[str, Any]:
    """What ``fewbeam replay`` runs: the sensitivities, and the "beyond the paper" variants.

    With ``boat_noise_rejection`` every sensitivity is replayed without rejection and a
    second time with ``boat_noise_rejection = true`` (rejection is on by default); with
    ``adaptive_sensitivity`` one more setting derives Δ per beam from the data
    (``adaptive_sensitivity = true``), so the summary and the figures show each effect
    beside the plain settings. Explicit ``--set`` values of the same keys apply to every
    setting instead.

    Parameters
    ----------
    path
        Run log (.nc) or ROS 2 bag.
    sensitivities
        Δ values (dB); ``None`` for the paper's 4, 7 and 10 dB.
    sets
        ``key=value`` avoider overrides (TOML values).
    out_dir
        Output directory.
    boat_noise_rejection, adaptive_sensitivity
        Add the variants described above.
    figures
        Write the figures.
    progress, planner
        As :func:`replay_log` (``planner``: keep the path planner; the default is purely
        reactive, as the paper's post-processing).

    Returns
    -------
    dict
        The summary (``summary.json``).
    """
    sens = tuple(DEFAULT_SENSITIVITIES_DB if sensitivities is None else sensitivities)
    overrides = parse_sets(sets)
    extra: list[ReplaySetting] = []
    if boat_noise_rejection and "boat_noise_rejection" not in overrides:
        extra += [ReplaySetting(s, {**overrides, "boat_noise_rejection": True}) for s in sens]
    if adaptive_sensitivity and "adaptive_sensitivity" not in overrides:
        extra.append(
            ReplaySetting(
                None,
                {**overrides, "adaptive_sensitivity": True},
                label="adaptive"
                + (", " + ", ".join(f"{k}={v}" for k, v in overrides.items()) if overrides else ""),
            )
        )
    return replay(
        path,
        sens,
        overrides,
        out_dir,
        extra_settings=extra,
        figures=figures,
        progress=progress,
        planner=planner,
    )
