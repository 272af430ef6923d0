"""One test per documented error of the decision package."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _decision_helpers import empty_maps, paper_2x2, paper_3d, paper_maker

from fewbeam.decision import DecisionConfig, DecisionMaker, TrajectoryModel
from fewbeam.errors import ConfigError, InputError
from fewbeam.map import PolarGrid
from fewbeam.sonar import SonarGeometry


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"actions": ("straight", "back")}, r"actions: unknown action\(s\) \['back'\]"),
        ({"actions": ("left", "right")}, "actions: must contain 'straight'"),
        ({"actions": ("straight", "left", "left")}, "actions: repeats an action"),
        ({"actions": "straight"}, "actions: must be a tuple of action names"),
        ({"c_d": 1.5}, r"c_d: must lie in \[0, 1\], got 1.5"),
        ({"c_d": -0.1}, "c_d: must be >= 0"),
        ({"waypoint_cost_c": -1.0}, "waypoint_cost_c: must be >= 0"),
        ({"collision_cost_c1": -5.0}, "collision_cost_c1: must be >= 0"),
        ({"manoeuvre_cost_cm": -0.1}, "manoeuvre_cost_cm: must be >= 0"),
        ({"horizon_s": 0.0}, "horizon_s: must be > 0"),
        ({"horizon_s": math.inf}, "horizon_s: must be a finite number"),
        ({"vehicle_radius_m": 0.0}, "vehicle_radius_m: must be > 0"),
        ({"margin_m": -0.1}, "margin_m: must be >= 0"),
        ({"risk_tolerance": 1.0}, r"risk_tolerance: must lie in \(0, 1\)"),
        ({"risk_tolerance": 0.0}, "risk_tolerance: must be > 0"),
        ({"release_factor": 1.5}, r"release_factor: must lie in \(0, 1\]"),
        ({"n_trajectories": 0}, "n_trajectories: must be an integer >= 1"),
        ({"hold_min_decisions": -1}, "hold_min_decisions: must be an integer >= 0"),
        ({"cache_size": 0}, "cache_size: must be an integer >= 1"),
        ({"trajectory_seed": 1.5}, "trajectory_seed: must be an integer"),
        ({"trajectory_model": "fast"}, "trajectory_model: must be a TrajectoryModel"),
        ({"max_speed_mps": -1.0}, "max_speed_mps: must be > 0"),
        ({"speed_step_mps": 0.0}, "speed_step_mps: must be > 0"),
    ],
)
def test_config_errors(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        DecisionConfig(**kwargs)  # type: ignore[arg-type]


def test_horizon_beyond_the_map_is_rejected() -> None:
    with pytest.raises(ConfigError, match=r"horizon_s: .* reaches .* beyond the map's 50 m"):
        DecisionMaker(paper_3d(), DecisionConfig(horizon_s=25.0, max_speed_mps=2.5))
    short = PolarGrid.from_geometry(SonarGeometry.paper_9beam().with_bins(40, 10.0))
    with pytest.raises(ConfigError, match="horizon_s"):
        DecisionMaker((short,), DecisionConfig())
    # the model's own speed spread counts: a wide spread lengthens the farthest trajectory
    wide = DecisionConfig(
        horizon_s=19.0, max_speed_mps=2.5, trajectory_model=TrajectoryModel(speed_rel_std=0.3)
    )
    with pytest.raises(ConfigError, match="horizon_s"):
        DecisionMaker(paper_3d(), wide)


def test_grid_errors() -> None:
    h, v = paper_2x2()
    (g,) = paper_3d()
    with pytest.raises(InputError, match=r"grids must be .* got kinds \('horizontal',\)"):
        DecisionMaker((h,))
    with pytest.raises(InputError, match="got kinds"):
        DecisionMaker((v, h))
    with pytest.raises(InputError, match="got kinds"):
        DecisionMaker((g, g))
    _, v_100 = PolarGrid.pair_from_geometry(SonarGeometry.paper_9beam().with_bins(100))
    with pytest.raises(InputError, match="same range bins"):
        DecisionMaker((h, v_100))
    with pytest.raises(InputError, match="config must be a DecisionConfig"):
        DecisionMaker((g,), {"c_d": 0.5})  # type: ignore[arg-type]


def test_choose_input_errors() -> None:
    dm = paper_maker("2x2")
    maps = tuple(empty_maps(dm.grids))
    with pytest.raises(InputError, match=r"must hold 2 array\(s\), one per grid"):
        dm.choose(maps[:1], 1.0)
    with pytest.raises(InputError, match=r"the vertical grid must have shape \(1, 5, 219\)"):
        dm.choose((maps[0], maps[1][:, :, :100]), 1.0)
    bad = maps[0].copy()
    bad[0, 0, 0] = 1.2
    with pytest.raises(InputError, match=r"horizontal grid must lie in \[0, 1\]"):
        dm.choose((bad, maps[1]), 1.0)
    bad[0, 0, 0] = np.nan
    with pytest.raises(InputError, match=r"must lie in \[0, 1\]"):
        dm.choose((bad, maps[1]), 1.0)
    with pytest.raises(InputError, match="speed_mps must be a finite number >= 0"):
        dm.choose(maps, -0.1)
    with pytest.raises(InputError, match="speed_mps must be a finite number >= 0"):
        dm.choose(maps, math.nan)
    with pytest.raises(InputError, match=r"speed_mps = 3 exceeds config.max_speed_mps = 2.5"):
        dm.choose(maps, 3.0)
    with pytest.raises(InputError, match="waypoint must be None or"):
        dm.choose(maps, 1.0, (0.1,))  # type: ignore[arg-type]
    with pytest.raises(InputError, match="waypoint must be None or"):
        dm.choose(maps, 1.0, (0.1, math.inf))
    # flat arrays are accepted as well as grid-shaped ones
    flat = tuple(m.ravel() for m in maps)
    assert dm.choose(flat, 1.0).expected_loss == dm.choose(maps, 1.0).expected_loss
