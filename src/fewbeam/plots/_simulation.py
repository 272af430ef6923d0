"""Figures of simulated pings: echograms and the expected-level breakdown (private module).

matplotlib and cmocean are imported inside the functions, so importing this module costs
nothing. The figures are :class:`matplotlib.figure.Figure` built without pyplot: they work
with any backend and never switch it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from fewbeam.errors import InputError
from fewbeam.plots._style import HELM_LABEL, action_colour, new_figure, thermal_colormap
from fewbeam.sonar import SonarGeometry

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from fewbeam.simulate import LevelComponents

__all__ = ["plot_echogram", "plot_level_breakdown"]

FloatArray = npt.NDArray[np.float64]


def _beam_rows(geometry: SonarGeometry, beams: Sequence[str | int] | None) -> list[int]:
    if beams is None:
        return list(range(geometry.n_beams))
    rows = []
    for b in beams:
        if isinstance(b, str):
            rows.append(geometry.beam_index(b))
        elif isinstance(b, int | np.integer) and not isinstance(b, bool):
            if not 0 <= int(b) < geometry.n_beams:
                raise InputError(
                    f"plot_echogram: beam row {b} is out of range 0..{geometry.n_beams - 1}"
                )
            rows.append(int(b))
        else:
            raise InputError(f"plot_echogram: beams must be names or rows, got {b!r}")
    if not rows:
        raise InputError("plot_echogram: beams must not be empty")
    return rows


def plot_echogram(
    ping_times_s: npt.ArrayLike,
    level_db: npt.ArrayLike,
    geometry: SonarGeometry,
    *,
    beams: Sequence[str | int] | None = None,
    commands: Sequence[str] | None = None,
    vmin_db: float | None = None,
    vmax_db: float | None = None,
    fig: Figure | None = None,
) -> Figure:
    """Echogram: one panel per beam, range (up) against ping time, level in colour.

    Parameters
    ----------
    ping_times_s
        Ping times (s), shape ``(n_pings,)``, increasing.
    level_db
        Received levels (dB re 1 µPa), shape ``(n_pings, n_beams, n_bins)``.
    geometry
        The sonar geometry (beam names, bin ranges).
    beams
        Beams to show, by name or row (default: all, in row order).
    commands
        Optional action name per ping (e.g. ``"straight"``, ``"left"``), drawn as a colour
        strip under each panel with a legend.
    vmin_db, vmax_db
        Colour limits (default: the 2nd and 99.8th percentiles of the finite levels).
    fig
        Figure to draw into (cleared); default a new one.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        Shapes disagree with the geometry or the times, a beam is unknown, or ``commands``
        has the wrong length.

    Examples
    --------
    >>> g = SonarGeometry.paper_9beam()
    >>> f = plot_echogram(np.arange(3) * 0.1, np.full((3, 9, 219), 80.0), g, beams=["C"])
    >>> len(f.axes) >= 1
    True
    """
    cmap = thermal_colormap()

    t, z = _echogram_input(ping_times_s, level_db, geometry, commands)
    rows = _beam_rows(geometry, beams)
    lo, hi = _colour_limits_db(z, vmin_db, vmax_db)
    if fig is None:
        fig = new_figure((9.0, 1.6 + 1.5 * len(rows)))
    else:
        fig.clear()
    gs = _panel_grid(fig, len(rows), strips=commands is not None)
    dt = float(np.median(np.diff(t))) if t.size > 1 else geometry.ping_interval_s
    t_edges = np.concatenate([t - dt / 2, [t[-1] + dt / 2]])
    r_edges = np.asarray(geometry.range_edges_m)
    names = sorted(set(commands)) if commands is not None else []
    cmd_map = _command_colours(names)
    mesh: Any = None
    first_ax = None
    k = 0
    for row in rows:
        ax = fig.add_subplot(gs[k, 0], sharex=first_ax)
        first_ax = first_ax or ax
        mesh = ax.pcolormesh(
            t_edges,
            r_edges,
            np.ma.masked_invalid(z[:, row, :].T),
            cmap=cmap,
            vmin=lo,
            vmax=hi,
            shading="flat",
            rasterized=True,
        )
        ax.set_ylabel(f"{geometry.beams[row].name}\nrange (m)")
        ax.tick_params(labelbottom=False)
        k += 1
        if commands is not None:
            cax = fig.add_subplot(gs[k, 0], sharex=first_ax)
            _command_strip(cax, t_edges, commands, names, cmd_map)
            k += 1
    last = fig.axes[-1]
    last.tick_params(labelbottom=True)
    last.set_xlabel("time (s)")
    cb_ax = fig.add_subplot(gs[:, 1])
    fig.colorbar(mesh, cax=cb_ax, label="level (dB re 1 µPa)")
    if commands is not None:
        _command_legend(fig, names, cmd_map)
    return fig


def _echogram_input(
    ping_times_s: npt.ArrayLike,
    level_db: npt.ArrayLike,
    geometry: SonarGeometry,
    commands: Sequence[str] | None,
) -> tuple[FloatArray, FloatArray]:
    """The echogram's times and levels as float arrays, checked against the geometry."""
    t = np.asarray(ping_times_s, dtype=np.float64)
    z = np.asarray(level_db, dtype=np.float64)
    if t.ndim != 1 or t.size == 0:
        raise InputError(f"plot_echogram: ping_times_s must be 1-D and non-empty, got {t.shape}")
    expected = (t.size, geometry.n_beams, geometry.n_bins)
    if z.shape != expected:
        raise InputError(
            f"plot_echogram: level_db must have shape (n_pings, n_beams, n_bins) = {expected}, "
            f"got {z.shape}"
        )
    if commands is not None and len(commands) != t.size:
        raise InputError(
            f"plot_echogram: commands must have one entry per ping ({t.size}), got {len(commands)}"
        )
    return t, z


def _colour_limits_db(
    z: FloatArray, vmin_db: float | None, vmax_db: float | None
) -> tuple[float, float]:
    """The level colour limits: those given, else the finite levels' 2nd and 99.8th percentiles."""
    finite = z[np.isfinite(z)]
    lo = vmin_db if vmin_db is not None else (float(np.percentile(finite, 2)) if finite.size else 0)
    hi = (
        vmax_db
        if vmax_db is not None
        else (float(np.percentile(finite, 99.8)) if finite.size else 1)
    )
    return lo, hi


def _panel_grid(fig: Figure, n_beams: int, *, strips: bool) -> Any:
    """The grid: a panel per beam (each with its command strip under it), a colour bar."""
    ratios: list[float] = []
    for _ in range(n_beams):
        ratios.append(1.0)
        if strips:
            ratios.append(0.12)
    return fig.add_gridspec(
        len(ratios), 2, width_ratios=[1.0, 0.025], height_ratios=ratios, hspace=0.15
    )


def _command_colours(names: Sequence[str]) -> Any:
    """A colour map with one colour per command name (grey when there are none)."""
    from matplotlib.colors import ListedColormap

    palette = [action_colour(n, i) for i, n in enumerate(names)] or ["0.88"]
    return ListedColormap(palette)


def _command_strip(
    cax: Any, t_edges: FloatArray, commands: Sequence[str], names: Sequence[str], cmd_map: Any
) -> None:
    """The strip under a beam's panel: each ping's command in its colour."""
    codes = np.array([names.index(c) for c in commands], dtype=float)[None, :]
    cax.pcolormesh(
        t_edges,
        [0.0, 1.0],
        codes,
        cmap=cmd_map,
        vmin=-0.5,
        vmax=len(names) - 0.5,
        shading="flat",
    )
    cax.set_yticks([])
    cax.tick_params(labelbottom=False)


def _command_legend(fig: Figure, names: Sequence[str], cmd_map: Any) -> None:
    """The commands' legend under the panels (the helm's for the empty name)."""
    from matplotlib.patches import Patch

    handles = [Patch(color=cmd_map(i), label=n or HELM_LABEL) for i, n in enumerate(names)]
    fig.legend(
        handles=handles,
        loc="lower center",
        ncol=max(len(names), 1),
        frameon=False,
        fontsize="small",
    )


def plot_level_breakdown(
    components: LevelComponents,
    geometry: SonarGeometry,
    beam: str | int,
    *,
    floor_db: float | None = None,
    ax: Any = None,
) -> Figure:
    """Expected level per range bin of one beam, split into echo, reverberation and noise.

    Parameters
    ----------
    components
        Expected levels of a ping (:meth:`fewbeam.simulate.PingSimulator.expected_levels`).
    geometry
        The sonar geometry.
    beam
        Beam name or row.
    floor_db
        Lower limit of the level axis (default: 20 dB below the noise).
    ax
        Axes to draw into; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        The beam is unknown or the components' shape disagrees with the geometry.
    """
    row = _beam_rows(geometry, [beam])[0]
    if components.total_db.shape != (geometry.n_beams, geometry.n_bins):
        raise InputError(
            f"plot_level_breakdown: components have shape {components.total_db.shape}, the "
            f"geometry needs {(geometry.n_beams, geometry.n_bins)}"
        )
    if ax is None:
        fig = new_figure((8.0, 4.0))
        ax = fig.subplots()
    else:
        fig = ax.figure
    r = np.asarray(geometry.bin_centres_m)
    styles = (
        ("seafloor_db", "seafloor reverberation", "tab:brown", "-"),
        ("surface_db", "surface reverberation", "tab:blue", "-"),
        ("volume_db", "volume reverberation", "tab:green", "-"),
        ("noise_db", "noise (ambient, receiver, boats)", "tab:gray", "--"),
        ("echo_db", "target echo", "tab:red", "-"),
        ("total_db", "total (expected)", "black", "-"),
    )
    for name, label, colour, ls in styles:
        y = np.asarray(getattr(components, name))[row]
        ax.plot(
            r,
            np.where(np.isfinite(y), y, np.nan),
            ls,
            color=colour,
            label=label,
            lw=2.0 if name == "total_db" else 1.2,
        )
    noise = float(np.nanmin(components.noise_db[row]))
    ax.set_ylim(bottom=floor_db if floor_db is not None else noise - 20.0)
    ax.set_xlim(0.0, geometry.max_range_m)
    ax.set_xlabel("range (m)")
    ax.set_ylabel("expected level (dB re 1 µPa)")
    ax.set_title(f"beam {geometry.beams[row].name}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", loc="upper right")
    return fig
