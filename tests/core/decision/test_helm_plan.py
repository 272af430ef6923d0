"""a⁰ as the helm's own plan, the side commitment and the blanking range (issue 12)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from _decision_helpers import empty_maps, paper_2x2, paper_3d

from fewbeam.decision import DecisionConfig, DecisionMaker, HelmPlan
from fewbeam.decision._trajectory import ACTIONS, TrajectoryEnsemble, TrajectoryModel
from fewbeam.errors import ConfigError

SPEED = 1.5


def _maker(**kw: object) -> DecisionMaker:
    cfg = DecisionConfig(n_trajectories=8, **kw)  # type: ignore[arg-type]
    return DecisionMaker(paper_3d(), cfg, np.random.default_rng(0))


def _block(maps: list[npt.NDArray[np.float64]], j: int, bins: slice, p: float = 0.95) -> None:
    maps[0][j, 2, bins] = p  # azimuth sector j, centre elevation


def test_plan_on_its_line_flies_straight() -> None:
    ens = TrajectoryEnsemble.sample(TrajectoryModel(), ACTIONS, 6, np.random.default_rng(1))
    plan = ens.plan_at_speed(
        SPEED, horizon_s=10.0, step_m=0.1, track_yaw_rad=0.0, cross_track_m=0.0,
        lookahead_m=10.0, pitch_cmd_rad=0.0,
    )  # fmt: skip
    nominal = plan.points_m[0, 0]
    assert np.abs(nominal[:, 1]).max() < 1e-9  # the nominal draw: no heading noise
    assert nominal[-1, 0] == pytest.approx(SPEED * 10.0, rel=1e-3)


def test_plan_returns_to_the_line_at_the_turn_rate_limit() -> None:
    """5 m to starboard of a line pointing 30 deg to port: the helm heads back to it."""
    model = TrajectoryModel()
    ens = TrajectoryEnsemble.sample(model, ACTIONS, 4, np.random.default_rng(2))
    ts = ens.plan_at_speed(
        SPEED, horizon_s=30.0, step_m=0.1, track_yaw_rad=math.radians(-30.0), cross_track_m=5.0,
        lookahead_m=10.0, pitch_cmd_rad=0.0,
    )  # fmt: skip
    path = ts.points_m[0, 0]
    # Cross-track of the line through (0, 5 m to port of the vehicle... ) in body axes:
    chi = math.radians(-30.0)
    normal = np.array([-math.sin(chi), math.cos(chi)])
    e = 5.0 + path[:, :2] @ normal
    assert abs(e[-1]) < 0.5  # back on the line
    assert ts.final_yaw_rad[0, 0] == pytest.approx(chi, abs=math.radians(3.0))
    # The course over 0.4 s chords (the plan's dynamics step is 0.2 s, the path between
    # linear), its rate within the turn-rate limit.
    every = int(np.searchsorted(ts.t_s, 0.4))
    sub, t_sub = path[::every], ts.t_s[::every]
    course = np.unwrap(np.arctan2(np.diff(sub[:, 1]), np.diff(sub[:, 0])))
    yaw_rate = np.diff(course) / np.diff(t_sub[1:])
    assert np.abs(yaw_rate).max() <= model.turn_rate_rps * 1.05


def test_takeover_is_judged_on_the_plan() -> None:
    """The course held is clear, but the helm's way back to its line crosses an echo."""
    maps = empty_maps(paper_3d())
    _block(maps, 0, slice(35, 70))  # H-2, 8-16 m
    back = HelmPlan(math.radians(-40.0), 6.0, 10.0)  # line to port, the vehicle 6 m right of it
    paper = _maker(a0="hold_heading").choose(tuple(maps), SPEED, (0.0, 0.0), plan=back)
    assert paper.collision_probability["straight"] < 0.1
    assert not paper.takeover  # the paper's a⁰ holds the heading: no danger seen
    dm = _maker()
    res = dm.choose(tuple(maps), SPEED, (0.0, 0.0), plan=back)
    assert res.plan_collision_probability > 0.5
    assert res.takeover
    assert res.action != "left"


def test_control_returns_only_when_the_way_back_is_clear() -> None:
    dm = _maker(hold_min_decisions=0)
    blocked = empty_maps(paper_3d())
    _block(blocked, 0, slice(35, 70))
    back = HelmPlan(math.radians(-40.0), 6.0, 10.0)
    assert dm.choose(tuple(blocked), SPEED, (0.0, 0.0), plan=back).takeover
    # Straight ahead is clear all along; while the way back is blocked, control stays.
    for _ in range(5):
        res = dm.choose(tuple(blocked), SPEED, (0.0, 0.0), plan=back)
        assert res.collision_probability["straight"] < 0.1
        assert res.takeover
    clear = empty_maps(paper_3d())
    assert not dm.choose(tuple(clear), SPEED, (0.0, 0.0), plan=back).takeover


def test_release_needs_the_risk_below_the_release_band() -> None:
    dm = _maker(hold_min_decisions=0, release_factor=0.3, a0="hold_heading")
    maps = empty_maps(paper_3d())
    _block(maps, 2, slice(40, 44), 0.9)
    assert dm.choose(tuple(maps), SPEED).takeover
    half = empty_maps(paper_3d())
    _block(half, 2, slice(40, 44), 0.02)  # P(straight) between 0.03 and 0.1
    res = dm.choose(tuple(half), SPEED)
    assert 0.03 < res.collision_probability["straight"] < 0.1
    assert res.takeover


def test_commitment_keeps_the_first_side() -> None:
    """With an echo dead ahead, left and right are equals; once left is taken, a map that
    slightly favours right does not flip the avoider to it."""
    dm = _maker(actions=("straight", "left", "right"), hold_min_decisions=0)
    maps = empty_maps(paper_3d())
    _block(maps, 2, slice(40, 44), 0.9)
    _block(maps, 3, slice(40, 44), 0.3)  # a little to starboard: left is better
    first = dm.choose(tuple(maps), SPEED)
    assert first.action == "left"
    flipped = empty_maps(paper_3d())
    _block(flipped, 2, slice(40, 44), 0.9)
    _block(flipped, 1, slice(44, 48), 0.05)  # now a trace to port: right looks better
    res = dm.choose(tuple(flipped), SPEED)
    assert res.best_action == "right"
    assert res.action == "left"
    assert res.side_reversals == 0
    free = DecisionMaker(
        paper_3d(),
        DecisionConfig(n_trajectories=8, actions=("straight", "left", "right"), commit_side=False,
                       hold_min_decisions=0),
        np.random.default_rng(0),
    )  # fmt: skip
    free.choose(tuple(maps), SPEED)
    assert free.choose(tuple(flipped), SPEED).action == "right"


def test_a_blocked_committed_side_may_reverse_once_counted() -> None:
    dm = _maker(actions=("straight", "left", "right"), hold_min_decisions=0)
    maps = empty_maps(paper_3d())
    _block(maps, 2, slice(40, 44), 0.9)
    _block(maps, 3, slice(40, 44), 0.3)
    assert dm.choose(tuple(maps), SPEED).action == "left"
    wall = empty_maps(paper_3d())
    _block(wall, 2, slice(40, 44), 0.9)
    for j in (0, 1):
        _block(wall, j, slice(20, 60), 0.95)  # a wall to port
    res = dm.choose(tuple(wall), SPEED)
    assert res.action == "right"
    assert res.side_reversals == 1


def _dive_then(lower: float) -> tuple[str, str, float]:
    """Commit to ``down`` (an echo ahead and above), then show ``lower`` in the cells below
    the track: the action taken, the best one and P(down) then."""
    dm = _maker(hold_min_decisions=0)
    first = empty_maps(paper_3d())
    for j, k, p in ((2, 2, 0.9), (2, 3, 0.5), (1, 2, 0.3), (3, 2, 0.3)):
        first[0][j, k, 40:44] = p
    assert dm.choose(tuple(first), SPEED).action == "down"
    later = empty_maps(paper_3d())
    for j, k, p in ((2, 2, 0.9), (2, 3, 0.5), (3, 2, 0.3)):
        later[0][j, k, 40:44] = p
    later[0][2, :2, 30:60] = lower  # the echo reaches below the track: a wall, say
    res = dm.choose(tuple(later), SPEED)
    return res.action, res.best_action, res.collision_probability["down"]


def test_a_committed_dive_gives_way_to_a_clear_turn_past_the_tolerance() -> None:
    """A wall through the water column shows in the vertical beams after the centre beam: a
    dive chosen on the centre beam alone is left for a clear turn once its risk passes the
    tolerance (0.1), well before it is more likely than not (a REMUS-100 at 1 m/s once
    held such a dive for 2.5 s into a wall, safety run c0003-e000057)."""
    action, best, p_down = _dive_then(0.01)
    assert 0.1 < p_down < 0.5
    assert best == "left"
    assert action == "left"
    # Below the tolerance the dive goes on.
    action, best, p_down = _dive_then(0.002)
    assert p_down < 0.1
    assert best == "left"
    assert action == "down"


def test_blanking_range_is_never_swept() -> None:
    """Near-field cells every trajectory starts in cannot tell actions apart: not swept."""
    maps = empty_maps(paper_2x2())
    maps[0][4, 0, 2:4] = 0.9  # H+2, 0.5-0.9 m
    res = DecisionMaker(
        paper_2x2(), DecisionConfig(n_trajectories=4), np.random.default_rng(0)
    ).choose(tuple(maps), SPEED)
    assert not res.takeover
    old = DecisionMaker(
        paper_2x2(), DecisionConfig(n_trajectories=4, blanking_m=0.0), np.random.default_rng(0)
    ).choose(tuple(maps), SPEED)
    assert old.collision_probability["straight"] == pytest.approx(
        old.collision_probability["left"], rel=1e-2
    )
    assert old.takeover


def test_bad_settings_are_named() -> None:
    with pytest.raises(ConfigError, match="a0"):
        DecisionConfig(a0="reactive")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="commit_side"):
        DecisionConfig(commit_side=1)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="blanking_m"):
        DecisionConfig(blanking_m=-1.0)


def _wall_across_the_fan(grids: tuple, starboard_rows: slice) -> list[npt.NDArray[np.float64]]:
    """A wall across every sector 8-12 m ahead, reaching nearer on the starboard side."""
    maps = empty_maps(grids)
    maps[0][:, 2, 35:52] = 0.99  # every azimuth sector, centre elevation
    maps[0][3:, 2, starboard_rows] = 0.99  # nearer to starboard: the wall's long side
    return maps


def test_saturated_turns_away_from_the_evidence() -> None:
    """Every action saturated: the avoider turns away from the side the sonar sees more of."""
    dm = _maker(actions=("straight", "left", "right"), hold_min_decisions=0)
    maps = _wall_across_the_fan(paper_3d(), slice(20, 35))
    res = dm.choose(tuple(maps), SPEED)
    assert min(res.collision_probability.values()) > 0.5  # saturated
    assert res.takeover
    assert res.action == "left"


def test_saturated_holds_a_committed_turn() -> None:
    """A committed turn is held while everything is saturated, whatever the ranking says."""
    dm = _maker(actions=("straight", "left", "right"), hold_min_decisions=0)
    maps = empty_maps(paper_3d())
    _block(maps, 2, slice(40, 44), 0.9)
    _block(maps, 3, slice(40, 44), 0.3)  # a little to starboard: left is better
    assert dm.choose(tuple(maps), SPEED).action == "left"
    mirrored = _wall_across_the_fan(paper_3d(), slice(20, 35))[0][::-1].copy()  # long side to port
    res = dm.choose((mirrored,), SPEED)
    assert min(res.collision_probability.values()) > 0.5
    assert res.best_action == "right"
    assert res.action == "left"
    assert res.side_reversals == 0
