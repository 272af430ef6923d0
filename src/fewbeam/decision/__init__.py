"""Decision: stochastic trajectories, swept cells, collision risk, expected loss, takeover.

Implements the collision-avoidance part of Morency, Stilwell & Krauss (sections Decision
Rule, Probabilistic Trajectory, Path Planning); see ``docs/theory-decision.md``.
"""

from fewbeam.decision._config import DecisionConfig
from fewbeam.decision._maker import DecisionMaker, DecisionResult, HelmPlan
from fewbeam.decision._sweep import locate_body_points, swept_cell_operator
from fewbeam.decision._trajectory import (
    ACTIONS,
    TrajectoryEnsemble,
    TrajectoryModel,
    TrajectorySet,
)

__all__ = [
    "ACTIONS",
    "DecisionConfig",
    "DecisionMaker",
    "DecisionResult",
    "HelmPlan",
    "TrajectoryEnsemble",
    "TrajectoryModel",
    "TrajectorySet",
    "locate_body_points",
    "swept_cell_operator",
]
