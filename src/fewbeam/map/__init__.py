"""Polar occupancy maps: the grid of beam footprints and the log-odds state on it."""

from fewbeam.map._grid import GridKind, PolarGrid

__all__ = ["GridKind", "PolarGrid"]
