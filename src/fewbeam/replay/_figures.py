"""Figures of a replay: paths with each setting's commands, the centre beam's echogram with
one row of commands per setting, polar-map slices per setting, detection and false alarms.

Each function takes a :class:`ReplayResult` and returns a :class:`matplotlib.figure.Figure`,
built without pyplot (the backend is never switched; matplotlib is imported inside the
functions) from :mod:`fewbeam.plots`' primitives; :func:`replay_figures` writes the set as PNG
files, each atomically. Here rather than in :mod:`fewbeam.plots`, which sits below the replay
and knows nothing of it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from fewbeam.io import Avoidance, RawCounts, RunLog
from fewbeam.map import PolarGrid
from fewbeam.plots import (
    ACTION_STYLE,
    add_polar_axes,
    new_figure,
    plot_map_slices,
    plot_path,
    save_figure,
    thermal_colormap,
)
from fewbeam.sonar import SonarGeometry

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from fewbeam.replay._core import ReplayResult

__all__ = [
    "centre_beam",
    "plot_replay_detection",
    "plot_replay_echogram",
    "plot_replay_maps",
    "plot_replay_paths",
    "replay_figures",
]


def centre_beam(geometry: SonarGeometry) -> int:
    """Row of the beam nearest the sonar's boresight (the paper's centre beam ``C``)."""
    if "C" in geometry.beam_names:
        return geometry.beam_index("C")
    off = [math.hypot(b.azimuth_rad, b.elevation_rad) for b in geometry.beams]
    return int(np.argmin(off))


#: The paper's names of its three sensitivities (Δ in dB).
PAPER_LEVELS: dict[float, str] = {10.0: "low", 7.0: "medium", 4.0: "high"}


def _paper_level(setting: Any) -> str | None:
    """``"low"`` / ``"medium"`` / ``"high"`` for a plain paper-method setting at 10 / 7 / 4 dB."""
    if setting.method != "paper" or setting.overrides or setting.sensitivity_db is None:
        return None
    return PAPER_LEVELS.get(float(setting.sensitivity_db))


def _label(setting: Any) -> str:
    """A setting's name, with the paper's level for its three plain settings."""
    level = _paper_level(setting)
    return setting.name if level is None else f"{level} ({setting.name})"


def _rows(result: ReplayResult) -> list[tuple[str, Avoidance]]:
    """``(label, decisions)`` of the recorded run (first, when there is one) and each setting.

    As the paper's figure: the recorded run, then its low, medium and high sensitivity
    (10, 7, 4 dB of the paper's method), then every other setting in the replay's order.
    """
    rows: list[tuple[str, Avoidance]] = []
    if result.log.avoidance is not None:
        rows.append(("recorded run", result.log.avoidance))
    paper = [r for r in result.results if _paper_level(r.setting) is not None]
    paper.sort(key=lambda r: -float(r.setting.sensitivity_db or 0.0))
    rows += [(_label(r.setting), r.avoidance) for r in paper]
    rows += [(r.setting.name, r.avoidance) for r in result.results if r not in paper]
    return rows


def _light_log(log: RunLog, avoidance: Avoidance) -> RunLog:
    """The log with other decisions and placeholder pings (for the path figure only)."""
    shape = (log.n_pings, log.geometry.n_beams, log.geometry.n_bins)
    return RunLog(
        log.geometry,
        log.ping_time_s,
        log.navigation,
        log.provenance,
        counts=RawCounts(np.broadcast_to(np.uint8(0), shape)),
        avoidance=avoidance,
        truth=log.truth,
    )


def plot_replay_paths(result: ReplayResult) -> Figure:
    """The recorded path with the commands each setting would have given, one panel each.

    Start circle, end cross, targets as asterisks, triangles where the setting had control
    pointing the way it commanded (port blue, starboard red), as :func:`plot_path`.
    """
    rows = _rows(result)
    n = len(rows)
    ncol = min(n, 2)
    nrow = math.ceil(n / ncol)
    fig = new_figure((6.0 * ncol, 5.2 * nrow))
    axes = fig.subplots(nrow, ncol, squeeze=False)
    for ax, (label, avoidance) in zip(axes.flat, rows, strict=False):
        plot_path(_light_log(result.log, avoidance), title=label, ax=ax)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle("recorded path and the commands of each setting (open loop)")
    fig.tight_layout()
    return fig


def _command_codes(avoidance: Avoidance, names: Sequence[str]) -> npt.NDArray[np.float64]:
    codes = np.full(avoidance.n_pings, np.nan)
    for k, name in enumerate(names):
        sel = avoidance.takeover & (np.array(avoidance.action) == name)
        codes[sel] = k
    return codes


def plot_replay_echogram(
    result: ReplayResult,
    *,
    beam: str | None = None,
    time_range_s: tuple[float, float] | None = None,
    title: str | None = None,
) -> Figure:
    """A beam's echogram (default the centre beam) with one row of commands per setting.

    The top row under the echogram is the recorded run's commands (when the log has them),
    then one row per setting in order; white where the helm had control.

    Parameters
    ----------
    result
        The replay.
    beam
        Beam name; default :func:`centre_beam`.
    time_range_s
        ``(start, end)`` of a close-up (s); default the whole log.
    title
        Figure title.
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    log = result.log
    g = log.geometry
    row = g.beam_index(beam) if beam is not None else centre_beam(g)
    t = log.ping_time_s
    sel = np.ones(t.size, dtype=np.bool_)
    if time_range_s is not None:
        sel = (t >= time_range_s[0]) & (t <= time_range_s[1])
        if not sel.any():
            sel = np.ones(t.size, dtype=np.bool_)
    idx = np.flatnonzero(sel)
    ts = t[idx]
    z = log.levels_db()[idx, row, :]
    dt = float(np.median(np.diff(t))) if t.size > 1 else g.ping_interval_s
    t_edges = np.concatenate([ts - dt / 2, [ts[-1] + dt / 2]])
    rows = _rows(result)
    fig = new_figure((11.0, 3.8 + 0.32 * len(rows)))
    gs = fig.add_gridspec(
        1 + len(rows), 2, width_ratios=[1.0, 0.02], height_ratios=[8.0] + [0.7] * len(rows),
        hspace=0.12,
    )  # fmt: skip
    ax = fig.add_subplot(gs[0, 0])
    finite = z[np.isfinite(z)]
    lo, hi = np.percentile(finite, [2, 99.8]) if finite.size else (0.0, 1.0)
    mesh = ax.pcolormesh(t_edges, g.range_edges_m, np.ma.masked_invalid(z.T),
                         cmap=thermal_colormap(), vmin=lo, vmax=hi, shading="flat",
                         rasterized=True)  # fmt: skip
    if result.truth is not None:
        ax.plot(ts, result.truth.target_range_m[idx], color="w", lw=0.8, ls=":", label="target")
        ax.legend(loc="upper right", fontsize=8)
    ax.set_ylabel(f"beam {g.beam_names[row]}\nrange (m)")
    ax.set_ylim(0, g.max_range_m)
    ax.tick_params(labelbottom=False)
    fig.colorbar(mesh, cax=fig.add_subplot(gs[0, 1]), label="level (dB re 1 µPa)")
    names = [n for n in ACTION_STYLE if n != "straight"]
    cmap = ListedColormap([ACTION_STYLE[n][1] for n in names])
    for k, (label, avoidance) in enumerate(rows):
        cax = fig.add_subplot(gs[1 + k, 0], sharex=ax)
        codes = _command_codes(avoidance, names)[idx][None, :]
        cax.pcolormesh(t_edges, [0.0, 1.0], np.ma.masked_invalid(codes), cmap=cmap,
                       vmin=-0.5, vmax=len(names) - 0.5, shading="flat")  # fmt: skip
        cax.set_yticks([0.5])
        cax.set_yticklabels([label], fontsize=8)
        cax.tick_params(labelbottom=k == len(rows) - 1)
    fig.axes[-1].set_xlabel("time (s)")
    handles = [Patch(color=ACTION_STYLE[n][1], label=n) for n in names]
    fig.legend(handles=handles, loc="upper right", ncol=len(names), frameon=False, fontsize=8)
    fig.suptitle(title or f"beam {g.beam_names[row]} and the commands of each setting")
    return fig


def _grids(geometry: SonarGeometry, occupancy: Any) -> tuple[PolarGrid, ...]:
    if "3d" in occupancy:
        return (PolarGrid.from_geometry(geometry),)
    return PolarGrid.pair_from_geometry(geometry)


def plot_replay_maps(result: ReplayResult, *, vmin: float = 1e-7) -> Figure:
    """Horizontal polar-map slices at the snapshot time, one panel per setting.

    The paper's figure of the map 21 m from the target; beams outlined in white, the
    colour scale logarithmic as :func:`plot_map_slices`.

    Raises
    ------
    ValueError
        The replay took no snapshot.
    """
    from matplotlib.colors import LogNorm

    taken = [r for r in result.results if r.snapshot is not None]
    if not taken:
        raise ValueError("plot_replay_maps: the replay took no map snapshot")
    g = result.log.geometry
    n = len(taken)
    fig = new_figure((4.2 * n, 4.6))
    norm = LogNorm(vmin=vmin, vmax=1.0)
    mesh = None
    for k, r in enumerate(taken):
        assert r.snapshot is not None
        if "3d" in r.snapshot:
            grid = PolarGrid.from_geometry(g)
            el0 = int(np.searchsorted(grid.elevation_edges_rad, 0.0, side="right") - 1)
            p = np.asarray(r.snapshot["3d"])[:, min(el0, grid.n_el - 1), :]
        else:
            grid = PolarGrid.pair_from_geometry(g)[0]
            p = np.asarray(r.snapshot["horizontal"])[:, 0, :]
        ax = add_polar_axes(fig, 1, n, k + 1)
        ax.set_theta_zero_location("N")
        ax.set_theta_direction(-1)
        th, rr = np.meshgrid(grid.azimuth_edges_rad, grid.range_edges_m, indexing="ij")
        mesh = ax.pcolormesh(th, rr, np.clip(p, vmin, 1.0), cmap=thermal_colormap(),
                             norm=norm, shading="flat")  # fmt: skip
        for e in grid.azimuth_edges_rad:
            ax.plot([e, e], [0, g.max_range_m], color="r", lw=0.8)
        if result.truth is not None and result.snapshot_index is not None:
            rng = result.truth.target_range_m[result.snapshot_index]
            if np.isfinite(rng):
                ax.plot(np.linspace(grid.azimuth_edges_rad[0], grid.azimuth_edges_rad[-1], 50),
                        np.full(50, rng), color="w", lw=0.6, ls=":")  # fmt: skip
        ax.set_thetamin(math.degrees(grid.azimuth_edges_rad[0]))
        ax.set_thetamax(math.degrees(grid.azimuth_edges_rad[-1]))
        ax.set_title(_label(r.setting), fontsize=10)
    assert mesh is not None  # one panel per snapshot, and there is one
    fig.colorbar(mesh, ax=fig.axes, shrink=0.7, label="P(occupied)")
    t = result.snapshot_time_s
    fig.suptitle(f"horizontal polar map at t = {t:.1f} s" if t is not None else "polar map")
    return fig


def plot_replay_detection(result: ReplayResult) -> Figure:
    """Detection range per beam, first takeover range and false-alarm rate per setting.

    Raises
    ------
    ValueError
        The log has no truth (nothing to score against).
    """
    if result.truth is None:
        raise ValueError("plot_replay_detection needs a log with truth")
    g = result.log.geometry
    res = result.results
    fig = new_figure((15, 4.5))
    ax1, ax2, ax3 = fig.subplots(1, 3, gridspec_kw={"width_ratios": [2.2, 1, 1]})
    width = 0.8 / max(len(res), 1)
    x = np.arange(g.n_beams)
    labels = [r.setting.name for r in res]
    for k, r in enumerate(res):
        det = r.metrics["detection"] or {}
        ranges = [det.get(n, {}).get("range_m") for n in g.beam_names]
        vals = np.array([np.nan if v is None else v for v in ranges], dtype=float)
        ax1.bar(x + (k - (len(res) - 1) / 2) * width, np.nan_to_num(vals), width, label=labels[k])
    ax1.set_xticks(x)
    ax1.set_xticklabels(g.beam_names)
    ax1.set_ylabel("target range at detection (m)")
    ax1.set_title("detection range per beam (0: not detected)")
    ax1.legend(fontsize=8)
    ax1.grid(True, axis="y", alpha=0.3)
    xs = np.arange(len(res))
    first = [r.metrics["first_takeover_range_m"] for r in res]
    ax2.bar(xs, [0.0 if v is None else v for v in first], color="tab:blue")
    ax2.set_title("clearance at the first takeover")
    ax2.set_ylabel("m")
    fa = [r.metrics["false_alarm_rate"] or 0.0 for r in res]
    ax3.bar(xs, fa, color="tab:red")
    ax3.set_title("false alarms per minute")
    for ax in (ax2, ax3):
        ax.set_xticks(xs)
        ax.set_xticklabels(labels, rotation=20, ha="right", fontsize=8)
        ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    return fig


def _closeup(result: ReplayResult) -> tuple[float, float] | None:
    t = result.log.ping_time_s
    if result.truth is not None:
        near = np.flatnonzero(result.truth.in_corridor)
        if near.size:
            i_min = near[np.argmin(result.truth.clearance_m[near])]
            start = float(t[near[0]])
            # From 25 m out (or the corridor entry) to a few seconds past closest approach.
            r = result.truth.target_range_m
            far = np.flatnonzero(np.nan_to_num(r, nan=np.inf) <= 25.0)
            if far.size:
                start = float(t[far[0]])
            return start - 2.0, float(t[i_min]) + 5.0
    if result.snapshot_index is not None:
        ts = float(t[result.snapshot_index])
        return ts - 15.0, ts + 15.0
    return None


def replay_figures(result: ReplayResult, out_dir: str | Path) -> list[str]:
    """Write the replay figures as PNG files into ``out_dir``; return their file names.

    ``replay_paths.png``, ``replay_echogram.png`` (whole leg), ``replay_echogram_closeup.png``
    (at the target), ``replay_maps.png`` and ``polar_map_<k>.png`` (per setting, both slices)
    when a snapshot was taken, ``replay_detection.png`` when the log has truth.
    """
    out = Path(out_dir)
    names: list[str] = []

    def save(fig: Figure, name: str) -> None:
        save_figure(fig, out / name)
        names.append(name)

    save(plot_replay_paths(result), "replay_paths.png")
    save(plot_replay_echogram(result), "replay_echogram.png")
    window = _closeup(result)
    if window is not None:
        save(
            plot_replay_echogram(result, time_range_s=window, title="close-up at the target"),
            "replay_echogram_closeup.png",
        )
    if any(r.snapshot is not None for r in result.results):
        save(plot_replay_maps(result), "replay_maps.png")
        for k, r in enumerate(result.results):
            if r.snapshot is not None:
                fig = plot_map_slices(
                    r.snapshot,
                    _grids(result.log.geometry, r.snapshot),
                    time_s=result.snapshot_time_s,
                )
                fig.suptitle(f"{r.setting.name}: polar map at t = {result.snapshot_time_s:.1f} s")
                save(fig, f"polar_map_{k}.png")
    if result.truth is not None:
        save(plot_replay_detection(result), "replay_detection.png")
    return names
