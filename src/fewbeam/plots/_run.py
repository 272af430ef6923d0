"""Figures of a run: the vehicle's path with its manoeuvres, risk per action, map slices.

Each function takes a :class:`fewbeam.io.RunLog` (a simulated run, a replay or an imported
recording) and returns a :class:`matplotlib.figure.Figure`, built without pyplot, so the
user's backend is never switched; :func:`run_figures` writes the standard set. Matplotlib is
imported inside the functions.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from fewbeam.io import RunLog, atomic_path
from fewbeam.map import PolarGrid
from fewbeam.plots._style import (
    ACTION_STYLE,
    HELM_LABEL,
    add_polar_axes,
    new_figure,
    thermal_colormap,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "ACTION_STYLE",
    "plot_map_slices",
    "plot_path",
    "plot_risk",
    "run_figures",
    "save_figure",
]


def save_figure(fig: Figure, path: str | Path, *, dpi: int = 130) -> Path:
    """Save a figure as PNG atomically; return the path.

    ``fig.savefig`` renders with matplotlib's PNG writer whatever the backend, and the
    figures of this package are not pyplot's, so nothing is left to close (a figure the
    caller made with pyplot stays open, the caller's to close).
    """
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi, bbox_inches="tight")
    return Path(path)


def plot_path(log: RunLog, *, title: str | None = None, ax: Any = None) -> Figure:
    """Map view of the vehicle's path with its commanded manoeuvres.

    Start circle, end cross, targets as asterisks; triangles where the avoider had control,
    pointing the way it commanded (port blue, starboard red, up green, down orange).
    """
    fig = new_figure((7, 6)) if ax is None else ax.figure
    ax = fig.add_subplot(1, 1, 1) if ax is None else ax
    nav = log.navigation
    north, east = nav.column("north_m"), nav.column("east_m")
    known = np.isfinite(north) & np.isfinite(east)
    if not known.any():  # a live run without a navigation feed: nothing to draw
        ax.text(0.5, 0.5, "no positions in this log's navigation", ha="center",
                va="center", transform=ax.transAxes)  # fmt: skip
        ax.set_axis_off()
        if title:
            ax.set_title(title)
        return fig
    north, east = np.where(known, north, np.nan), np.where(known, east, np.nan)
    first, last = np.flatnonzero(known)[[0, -1]]
    ax.plot(east, north, color="0.35", lw=1.0, label="path")
    ax.plot(east[first], north[first], "o", mfc="none", mec="k", ms=10, label="start")
    ax.plot(east[last], north[last], "x", color="k", ms=10, mew=2, label="end")
    if log.truth is not None and log.truth.n_targets:
        tp = log.truth.target_position_ned_m
        for k in range(log.truth.n_targets):
            ax.plot(
                tp[:, k, 1], tp[:, k, 0], "*", color="k", ms=14, label="target" if k == 0 else None
            )
    if log.avoidance is not None:
        av = log.avoidance
        idx = nav.nearest_index(log.ping_time_s)
        actions = np.array(av.action)
        for action, (marker, colour) in ACTION_STYLE.items():
            if action == "straight":
                continue
            sel = av.takeover & (actions == action)
            if sel.any():
                ax.plot(east[idx[sel]], north[idx[sel]], marker, color=colour, ms=6,
                        ls="none", label=f"{action}")  # fmt: skip
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or "vehicle path and commanded manoeuvres")
    return fig


def plot_risk(log: RunLog, *, risk_tolerance: float | None = None) -> Figure:
    """Collision probability per action over time, with the takeovers shaded."""
    if log.avoidance is None:
        raise ValueError("plot_risk needs a log with an Avoidance group")
    av = log.avoidance
    fig = new_figure((10, 4))
    ax = fig.subplots()
    t = log.ping_time_s
    floor = 1e-8
    for k, name in enumerate(av.action_names):
        colour = ACTION_STYLE.get(name, ("o", None))[1]
        ax.semilogy(t, np.maximum(av.collision_probability[:, k], floor), lw=1.0,
                    color=colour, label=name)  # fmt: skip
    if risk_tolerance is not None:
        ax.axhline(risk_tolerance, color="k", ls="--", lw=0.8, label="risk tolerance")
    on = av.takeover.astype(float)
    ax.fill_between(t, floor, 1.0, where=on > 0, color="0.85", step="mid", label="takeover")
    ax.set_ylim(floor, 1.0)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("P(collision | action)")
    ax.legend(loc="upper left", fontsize=8, ncol=3)
    ax.grid(True, alpha=0.3, which="both")
    ax.set_title("risk per action")
    return fig


def _sector_outlines(ax: Any, edges_rad: npt.NDArray[np.float64], max_range_m: float) -> None:
    for e in edges_rad:
        ax.plot([e, e], [0, max_range_m], color="w", lw=0.8, alpha=0.8)


def plot_map_slices(
    occupancy: Mapping[str, npt.NDArray[np.floating[Any]]],
    grids: Sequence[PolarGrid],
    *,
    time_s: float | None = None,
    vmin: float = 1e-7,
    titles: Sequence[str] | None = None,
) -> Figure:
    """Horizontal (top view) and vertical (side view) slices of the polar map.

    ``occupancy`` maps grid kind to probabilities shaped like the grid: ``"horizontal"``
    and ``"vertical"`` for the 2 x 2-D map, ``"3d"`` for the full map (sliced through the
    centre sector). Beam outlines are drawn in white; the colour scale is logarithmic.
    """
    from matplotlib.colors import LogNorm

    cmap = thermal_colormap()
    by_kind = {g.kind: g for g in grids}
    if "3d" in occupancy:
        g3 = by_kind["3d"]
        p3 = np.asarray(occupancy["3d"])
        k0 = int(np.searchsorted(g3.elevation_edges_rad, 0.0, side="right") - 1)
        j0 = int(np.searchsorted(g3.azimuth_edges_rad, 0.0, side="right") - 1)
        h_p, h_edges = p3[:, min(k0, g3.n_el - 1), :], g3.azimuth_edges_rad
        v_p, v_edges = p3[min(j0, g3.n_az - 1), :, :], g3.elevation_edges_rad
        r_edges = g3.range_edges_m
    else:
        gh, gv = by_kind["horizontal"], by_kind["vertical"]
        h_p, h_edges = np.asarray(occupancy["horizontal"])[:, 0, :], gh.azimuth_edges_rad
        v_p, v_edges = np.asarray(occupancy["vertical"])[0, :, :], gv.elevation_edges_rad
        r_edges = gh.range_edges_m
    norm = LogNorm(vmin=vmin, vmax=1.0)
    fig = new_figure((11, 5))
    labels = titles or ("horizontal map (top view)", "vertical map (side view)")
    mesh = None
    for n, (p, edges, label) in enumerate(((h_p, h_edges, labels[0]), (v_p, v_edges, labels[1]))):
        top_view = n == 0  # azimuth from north, clockwise; elevation from east, up
        ax = add_polar_axes(fig, 1, 2, n + 1)
        ax.set_theta_zero_location("N" if top_view else "E")
        ax.set_theta_direction(-1 if top_view else 1)
        th, rr = np.meshgrid(edges, r_edges, indexing="ij")
        mesh = ax.pcolormesh(th, rr, np.clip(p, vmin, 1.0), cmap=cmap, norm=norm, shading="flat")
        _sector_outlines(ax, edges, float(r_edges[-1]))
        ax.set_thetamin(math.degrees(edges[0]))
        ax.set_thetamax(math.degrees(edges[-1]))
        ax.set_title(label, fontsize=10)
    assert mesh is not None  # two panels drawn
    fig.colorbar(mesh, ax=fig.axes, shrink=0.7, label="P(occupied)")
    if time_s is not None:
        fig.suptitle(f"polar map at t = {time_s:.1f} s")
    return fig


def run_figures(
    log: RunLog,
    out_dir: str | Path,
    *,
    occupancy: Mapping[str, npt.NDArray[np.floating[Any]]] | None = None,
    occupancy_time_s: float | None = None,
    risk_tolerance: float | None = None,
) -> list[str]:
    """Write the standard figures of a run as PNG files; return their file names."""
    from fewbeam.plots._simulation import plot_echogram

    out = Path(out_dir)
    names: list[str] = []
    g = log.geometry
    commands = None
    if log.avoidance is not None:
        commands = [
            a if t else HELM_LABEL
            for a, t in zip(log.avoidance.action, log.avoidance.takeover, strict=True)
        ]
    if log.level_db is not None:
        beams = [g.beam_names[i] for i in g.horizontal_fan_indices] or list(g.beam_names)
        fig = plot_echogram(log.ping_time_s, log.level_db, g, beams=beams, commands=commands)
        save_figure(fig, out / "echogram_horizontal.png")
        names.append("echogram_horizontal.png")
        vbeams = [g.beam_names[i] for i in g.vertical_fan_indices]
        if len(vbeams) > 1:
            fig = plot_echogram(log.ping_time_s, log.level_db, g, beams=vbeams, commands=commands)
            save_figure(fig, out / "echogram_vertical.png")
            names.append("echogram_vertical.png")
    save_figure(plot_path(log), out / "path.png")
    names.append("path.png")
    if log.avoidance is not None:
        save_figure(plot_risk(log, risk_tolerance=risk_tolerance), out / "risk.png")
        names.append("risk.png")
    if occupancy:
        grids: tuple[PolarGrid, ...]
        if "3d" in occupancy:
            grids = (PolarGrid.from_geometry(g),)
        else:
            grids = PolarGrid.pair_from_geometry(g)
        fig = plot_map_slices(occupancy, grids, time_s=occupancy_time_s)
        save_figure(fig, out / "polar_map.png")
        names.append("polar_map.png")
    return names
