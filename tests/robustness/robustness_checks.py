"""Invariants every :class:`fewbeam.Decision` keeps, whatever the input (issue 8).

A uniquely named helper module (not ``conftest``) so that ``from robustness_checks import
check`` cannot pick up another directory's helpers when the whole suite runs.
"""

from __future__ import annotations

import math

import numpy as np

from fewbeam import Avoider
from fewbeam.avoider import Decision, HealthFlag


def check(av: Avoider, d: object) -> Decision:
    """Assert the invariants of a decision and of the avoider's map; returns the decision."""
    assert isinstance(d, Decision)
    actions = av.config.decision.actions
    assert d.action in actions
    assert d.best_action in actions
    assert math.isfinite(d.t_s)
    assert set(d.collision_probability) == set(actions)
    assert set(d.expected_loss) == set(actions)
    for a in actions:
        p, loss = d.collision_probability[a], d.expected_loss[a]
        assert math.isfinite(p), (a, p)
        assert 0.0 <= p <= 1.0, (a, p)
        assert math.isfinite(loss), (a, loss)
    for grid in av.occupancy().values():
        assert np.isfinite(grid).all()
        assert (grid >= 0.0).all()
        assert (grid <= 1.0).all()
    assert isinstance(d.health.flags, HealthFlag)
    assert len(d.health.messages) >= bin(int(d.health.flags)).count("1")
    assert all(isinstance(m, str) and m for m in d.health.messages)
    return d
