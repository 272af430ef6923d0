"""Shared figure style: one colour per avoidance command, in every figure; the level and
probability colour map; new figures."""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

if TYPE_CHECKING:
    from matplotlib.colors import Colormap
    from matplotlib.figure import Figure
    from matplotlib.projections.polar import PolarAxes

__all__ = [
    "ACTION_STYLE",
    "HELM_LABEL",
    "action_colour",
    "add_polar_axes",
    "new_figure",
    "thermal_colormap",
]

#: Marker and colour of each avoidance command (port blue, starboard red, as the paper).
ACTION_STYLE: dict[str, tuple[str, str]] = {
    "left": ("<", "tab:blue"),
    "right": (">", "tab:red"),
    "up": ("^", "tab:green"),
    "down": ("v", "tab:orange"),
    "straight": ("o", "0.35"),
}

#: Label of the pings at which the helm (mission guidance) had control.
HELM_LABEL = "helm"

_OTHER = ("tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")


def action_colour(name: str, index: int = 0) -> str:
    """Colour of a command name: the action's own, light grey for the helm, else a spare."""
    if name in ACTION_STYLE:
        return ACTION_STYLE[name][1]
    if name in (HELM_LABEL, ""):
        return "0.88"
    return _OTHER[index % len(_OTHER)]


def new_figure(figsize: tuple[float, float]) -> Figure:
    """A new matplotlib Figure of ``figsize`` inches, outside pyplot.

    Built as :class:`matplotlib.figure.Figure` directly: no backend is chosen or switched,
    pyplot keeps no reference (the figure is freed with its last reference, no ``close``),
    and :meth:`~matplotlib.figure.Figure.savefig` renders it whatever the backend. Jupyter
    shows a returned figure as any other (with its inline backend on, as after
    ``%matplotlib inline`` or importing pyplot). Matplotlib is imported here, not at import.
    """
    from matplotlib.figure import Figure

    return Figure(figsize=figsize)


def add_polar_axes(fig: Figure, nrows: int, ncols: int, index: int) -> PolarAxes:
    """``fig.add_subplot(nrows, ncols, index, projection="polar")``, typed as polar axes."""
    return cast("PolarAxes", fig.add_subplot(nrows, ncols, index, projection="polar"))


def thermal_colormap() -> Colormap:
    """cmocean's ``thermal`` colour map, of every level and occupancy figure.

    cmocean is imported here, not at import, silencing the DeprecationWarning matplotlib
    3.11 gives for an argument cmocean builds its colour maps with.
    """
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import cmocean
    return cast("Colormap", cmocean.cm.thermal)
