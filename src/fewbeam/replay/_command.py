"""``fewbeam replay``: read a run log or a ROS 2 bag, replay it, write the summary and figures."""

from __future__ import annotations

import itertools
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fewbeam import __version__
from fewbeam.errors import InputError
from fewbeam.io import RunLog, import_bag, read_run_log, write_json_atomic
from fewbeam.replay._core import Progress, ReplayResult, recorded_config, replay_log
from fewbeam.replay._settings import Method, ReplaySetting, parse_sets

__all__ = [
    "DEFAULT_SENSITIVITIES_DB",
    "PAPER_SNAPSHOT",
    "load_recording",
    "paper_comparison",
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
        entries.append(
            {**result.recorded_metrics, "method": "recorded", "snapshot_beams": None,
             "snapshot_vertical_beams": None}  # no map recorded
        )  # fmt: skip
    for r in result.results:
        entries.append(
            {
                **r.metrics,
                "method": r.setting.method,
                "snapshot_beams": result.snapshot_beams(r),
                "snapshot_vertical_beams": result.snapshot_beams(r, "vertical"),
            }
        )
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
        "paper_comparison": paper_comparison(entries),
        "entries": entries,
    }


#: What the paper's 21 m map shows per sensitivity (dB): the beams of the horizontal slice
#: that hold the float ("adjacent" stands for either horizontal neighbour of ``C``).
PAPER_SNAPSHOT: dict[float, tuple[str, ...]] = {10.0: (), 7.0: ("C",), 4.0: ("C", "adjacent")}


def _matches_paper(sens: float, beams: Sequence[str] | None) -> bool | None:
    want = PAPER_SNAPSHOT.get(sens)
    if want is None or beams is None:
        return None
    got = set(beams)
    if "adjacent" not in want:
        return got == set(want)
    side = got - {"C"}
    return "C" in got and len(side) == 1 and side <= {"H-1", "H+1"}


def _strictly(values: Sequence[float | None], increasing: bool) -> bool | None:
    if len(values) < 2 or any(v is None for v in values):
        return None
    pairs = itertools.pairwise(values)
    return all((a < b) if increasing else (a > b) for a, b in pairs)  # type: ignore[operator]


def paper_comparison(entries: Sequence[Mapping[str, Any]]) -> dict[str, Any] | None:
    """The paper's post-processing table from the summary's entries, or ``None``.

    The plain entries of the paper's method (no overrides, fixed Δ), by Δ ascending (high
    to low sensitivity): first detection, false-alarm rate, left↔right switches before the
    commitment, and the beams of the horizontal slice holding the target at the snapshot,
    with the paper's checks: first detections strictly later and false alarms strictly
    rarer as Δ rises, and the snapshot as the paper's (none at 10 dB, ``C`` at 7 dB, ``C``
    and one adjacent beam at 4 dB; ``None`` for other Δ).

    >>> e = [{"method": "paper", "settings": {}, "sensitivity_db": d, "first_detection_time_s": t,
    ...       "false_alarm_rate": f, "side_switches_before_commit": 0, "snapshot_beams": b}
    ...      for d, t, f, b in [(10.0, 3.0, 0.1, []), (4.0, 1.0, 0.5, ["C", "H-1"]),
    ...                         (7.0, 2.0, 0.2, ["C"])]]
    >>> c = paper_comparison(e)
    >>> c["first_detection_strictly_ordered"], c["false_alarm_strictly_ordered"]
    (True, True)
    >>> c["snapshot_as_paper"], c["settings"]["4 dB"]["snapshot_beams"]
    (True, ['C', 'H-1'])
    """
    plain = [
        e
        for e in entries
        if e.get("method") == "paper"
        and not e.get("settings")
        and e.get("sensitivity_db") is not None
    ]
    rows = sorted(plain, key=lambda e: float(e["sensitivity_db"]))
    if not rows:
        return None
    table = {
        f"{float(e['sensitivity_db']):g} dB": {
            "sensitivity_db": float(e["sensitivity_db"]),
            "first_detection_time_s": e.get("first_detection_time_s"),
            "false_alarm_rate": e.get("false_alarm_rate"),
            "side_switches_before_commit": e.get("side_switches_before_commit"),
            "snapshot_beams": e.get("snapshot_beams"),
            "snapshot_as_paper": _matches_paper(
                float(e["sensitivity_db"]), e.get("snapshot_beams")
            ),
        }
        for e in rows
    }
    snap = [v["snapshot_as_paper"] for v in table.values()]
    return {
        "settings": table,
        "first_detection_strictly_ordered": _strictly(
            [e.get("first_detection_time_s") for e in rows], increasing=True
        ),
        "false_alarm_strictly_ordered": _strictly(
            [e.get("false_alarm_rate") for e in rows], increasing=False
        ),
        "side_switches_fall_with_sensitivity": _strictly(
            [e.get("side_switches_before_commit") for e in rows], increasing=True
        ),
        "snapshot_as_paper": None if any(v is None for v in snap) else all(snap),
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
    method: Method = "paper",
    toolkit_entry: bool = True,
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
    method
        How the sensitivities decide (:class:`ReplaySetting`): ``"paper"`` (default) the
        paper's method, as its post-processing; ``"toolkit"`` the recorded settings.
    toolkit_entry
        With ``method="paper"``, add one entry of fewbeam's default avoider, the recorded
        settings at the recorded sensitivity (and the overrides), beside the paper's.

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
    settings = [ReplaySetting(float(s), overrides, method=method) for s in sensitivities]
    if any("boat_noise_rejection" in e.overrides for e in extra_settings) and (
        "boat_noise_rejection" not in overrides
    ):
        # Beside rejection variants, the plain settings are the ones without it (whatever
        # the recorded run used), so that the summary shows what rejection changes.
        settings = [
            ReplaySetting(s.sensitivity_db, {**s.overrides, "boat_noise_rejection": False},
                          label=s.name, method=s.method)
            for s in settings
        ]  # fmt: skip
    settings += list(extra_settings)
    if not settings:
        raise InputError("replay: give at least one sensitivity or setting")
    log = load_recording(path)
    if method == "paper" and toolkit_entry and settings:
        settings.append(_toolkit_setting(log, overrides))
    result = replay_log(
        log, settings, snapshot_time_s=snapshot_time_s, progress=progress, planner=planner
    )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names: list[str] = []
    if figures:
        from fewbeam.replay._figures import replay_figures

        names = replay_figures(result, out)
    summary = replay_summary(result, str(path), planner)
    summary["figures"] = names
    write_json_atomic(out / "summary.json", summary)
    return summary


def _toolkit_setting(log: RunLog, overrides: Mapping[str, Any]) -> ReplaySetting:
    """fewbeam's default avoider as recorded (the log's settings and sensitivity)."""
    sens = recorded_config(log).measurement.sensitivity_db
    return ReplaySetting(None, overrides, label=f"toolkit default, {sens:g} dB", method="toolkit")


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
    method: Method = "paper",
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
    method
        As :func:`replay` (default the paper's method, with one entry of fewbeam's
        default avoider beside it).

    Returns
    -------
    dict
        The summary (``summary.json``).
    """
    sens = tuple(DEFAULT_SENSITIVITIES_DB if sensitivities is None else sensitivities)
    overrides = parse_sets(sets)
    extra: list[ReplaySetting] = []
    if boat_noise_rejection and "boat_noise_rejection" not in overrides:
        extra += [
            ReplaySetting(s, {**overrides, "boat_noise_rejection": True}, method=method)
            for s in sens
        ]
    if adaptive_sensitivity and "adaptive_sensitivity" not in overrides:
        extra.append(
            ReplaySetting(
                None,
                {**overrides, "adaptive_sensitivity": True},
                label="adaptive"
                + (", " + ", ".join(f"{k}={v}" for k, v in overrides.items()) if overrides else ""),
                method=method,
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
        method=method,
    )
