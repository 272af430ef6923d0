"""Polar occupancy maps: the grid of beam footprints and the log-odds state on it."""

from fewbeam.map._grid import GridKind, PolarGrid
from fewbeam.map._occupancy import MapRepresentation, OccupancyGrid, PolarMap

__all__ = ["GridKind", "MapRepresentation", "OccupancyGrid", "PolarGrid", "PolarMap"]
