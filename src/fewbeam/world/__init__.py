"""The simulated world: water, bottom, surface, targets and boats, with truth queries.

Positions are NED (m) with the surface at z = 0; see ``docs/conventions.md``. The world is
what the sonar simulator (:mod:`fewbeam.simulate`) ensonifies and what closed-loop runs
check collisions against.
"""

from fewbeam.world._boats import Boat
from fewbeam.world._claytor import (
    CLAYTOR_ANCHOR_NE_M,
    CLAYTOR_BOTTOM_DEPTH_M,
    CLAYTOR_FLOAT_DEPTH_M,
    CLAYTOR_FLOAT_TS_DB,
    CLAYTOR_TEMPERATURE_PROFILE,
    claytor_world,
)
from fewbeam.world._scatterers import Scatterers
from fewbeam.world._seafloor import Seafloor
from fewbeam.world._targets import Box, Cylinder, Sphere, Target, TetheredFloat
from fewbeam.world._water import Surface, Water
from fewbeam.world._world import World

__all__ = [
    "CLAYTOR_ANCHOR_NE_M",
    "CLAYTOR_BOTTOM_DEPTH_M",
    "CLAYTOR_FLOAT_DEPTH_M",
    "CLAYTOR_FLOAT_TS_DB",
    "CLAYTOR_TEMPERATURE_PROFILE",
    "Boat",
    "Box",
    "Cylinder",
    "Scatterers",
    "Seafloor",
    "Sphere",
    "Surface",
    "Target",
    "TetheredFloat",
    "Water",
    "World",
    "claytor_world",
]
