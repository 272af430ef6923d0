"""Motion model: propagate the polar map between pings with the vehicle's motion.

Translation (surge, sway, heave) then rotation (yaw, pitch), decoupled as in Morency,
Stilwell & Krauss [Motion Model]; velocity distributions with a few weighted samples;
overlap operators precomputed and cached. See ``docs/theory-map-motion.md``.
"""

from fewbeam.motion._config import CombineRule, MotionConfig
from fewbeam.motion._distribution import Marginal, MotionDistribution, motion_distribution_from_nav
from fewbeam.motion._propagator import Propagator
from fewbeam.motion._rotation import sector_overlap
from fewbeam.motion._translation import SparseOperator, ray_directions, translation_operator

__all__ = [
    "CombineRule",
    "Marginal",
    "MotionConfig",
    "MotionDistribution",
    "Propagator",
    "SparseOperator",
    "motion_distribution_from_nav",
    "ray_directions",
    "sector_overlap",
    "translation_operator",
]
