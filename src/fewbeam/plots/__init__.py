"""Figures (matplotlib, imported lazily inside each function; needs the ``tools`` extra).

Results are objects and plots are separate functions that take them: a
:class:`fewbeam.io.RunLog` for runs, the simulator's level components, campaign results.
Every function returns a :class:`matplotlib.figure.Figure` built without pyplot: drawing
never chooses or switches the user's backend and leaves no figure open in pyplot.
:func:`save_figure` writes one as PNG atomically. The primitives :func:`new_figure`,
:func:`add_polar_axes`, :func:`thermal_colormap` and :data:`ACTION_STYLE` are public for the
layers above that draw their own figures (the replay's are in :mod:`fewbeam.replay`).
"""

from fewbeam.plots._campaign import (
    campaign_figures,
    plot_clearance_histograms,
    plot_collision_rates,
    plot_detection_ranges,
    plot_tradeoff,
)
from fewbeam.plots._run import (
    plot_map_slices,
    plot_path,
    plot_risk,
    run_figures,
    save_figure,
)
from fewbeam.plots._simulation import plot_echogram, plot_level_breakdown
from fewbeam.plots._style import (
    ACTION_STYLE,
    HELM_LABEL,
    action_colour,
    add_polar_axes,
    new_figure,
    thermal_colormap,
)

__all__ = [
    "ACTION_STYLE",
    "HELM_LABEL",
    "action_colour",
    "add_polar_axes",
    "campaign_figures",
    "new_figure",
    "plot_clearance_histograms",
    "plot_collision_rates",
    "plot_detection_ranges",
    "plot_echogram",
    "plot_level_breakdown",
    "plot_map_slices",
    "plot_path",
    "plot_risk",
    "plot_tradeoff",
    "run_figures",
    "save_figure",
    "thermal_colormap",
]
