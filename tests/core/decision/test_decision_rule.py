"""The decision rule on the paper's grids: risk, costs, takeover, hysteresis, properties."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import numpy.typing as npt
import pytest
from _decision_helpers import PRIOR, empty_maps, paper_2x2, paper_3d, paper_maker
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam.decision import ACTIONS, DecisionConfig, DecisionMaker, DecisionResult
from fewbeam.errors import InputError

SPEED = 1.5
KINDS = ["3d", "2x2"]


def _maps(kind: str) -> list[npt.NDArray[np.float64]]:
    return empty_maps(paper_3d() if kind == "3d" else paper_2x2())


def _put(maps: list[npt.NDArray[np.float64]], kind: str, where: str, bins: slice, p: float) -> None:
    """Echo in a beam sector: 'C', 'H+1', 'H-1', 'V-1', 'V+1' (the centre in both 2-D maps)."""
    if kind == "3d":
        j, k = {"C": (2, 2), "H+1": (3, 2), "H-1": (1, 2), "V-1": (2, 1), "V+1": (2, 3)}[where]
        maps[0][j, k, bins] = p
    elif where == "C":
        maps[0][2, 0, bins] = p
        maps[1][0, 2, bins] = p
    elif where.startswith("H"):
        maps[0][3 if where == "H+1" else 1, 0, bins] = p
    else:
        maps[1][0, 1 if where == "V-1" else 3, bins] = p


def _choose(kind: str, maps: list[npt.NDArray[np.float64]], **kw: object) -> DecisionResult:
    dm = paper_maker(kind)
    dm.reset()
    return dm.choose(tuple(maps), SPEED, **kw)  # type: ignore[arg-type]


# ------------------------------------------------------------------ empty map
@pytest.mark.parametrize("kind", KINDS)
def test_empty_map_risk_is_cells_times_prior_and_no_takeover(kind: str) -> None:
    dm = paper_maker(kind)
    dm.reset()
    res = dm.choose(tuple(_maps(kind)), SPEED, (0.0, 0.0))
    assert not res.takeover
    assert res.action == "straight"
    a = dm.swept_operator(SPEED)
    n_r = dm.grids[0].n_r
    w = np.concatenate(
        [np.broadcast_to((n_r - np.arange(n_r) * 0.8) / n_r, g.shape).ravel() for g in dm.grids]
    )
    weighted_cells = (a @ w).reshape(len(ACTIONS), -1).mean(axis=1)
    for k, action in enumerate(ACTIONS):
        assert res.collision_probability[action] == pytest.approx(
            weighted_cells[k] * PRIOR, rel=1e-3
        )
        # a few hundred cells: P near 1e-4, three orders below the tolerance
        assert 1e-5 < res.collision_probability[action] < 1e-3 * 1.0
    assert max(res.collision_probability.values()) < dm.config.risk_tolerance / 100


def test_c_d_zero_weighs_every_cell_equally() -> None:
    dm = DecisionMaker(
        paper_3d(), DecisionConfig(c_d=0.0, n_trajectories=3), np.random.default_rng(0)
    )
    p = 0.001
    res = dm.choose((np.full(dm.grids[0].shape, p),), SPEED)
    n_swept = dm.swept_operator(SPEED).getnnz(axis=1).reshape(len(ACTIONS), -1)
    expected = (1.0 - (1.0 - p) ** n_swept).mean(axis=1)
    got = [res.collision_probability[a] for a in ACTIONS]
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    # with c_d = 1 the last range bin weighs 1 / I_x
    dm1 = DecisionMaker(
        paper_3d(),
        DecisionConfig(c_d=1.0, horizon_s=20.0, n_trajectories=1, max_speed_mps=2.3),
        np.random.default_rng(0),
    )
    (g,) = dm1.grids
    maps = np.zeros(g.shape)
    i_far = int(np.max(dm1.swept_operator(2.3).indices[:50] % g.n_r))
    maps[2, 2, i_far] = 1.0
    r1 = dm1.choose((maps,), 2.3)
    assert r1.collision_probability["straight"] == pytest.approx((g.n_r - i_far) / g.n_r)


# ------------------------------------------------------------------- obstacles
@pytest.mark.parametrize("kind", KINDS)
def test_centre_obstacle_makes_straight_the_riskiest(kind: str) -> None:
    maps = _maps(kind)
    _put(maps, kind, "C", slice(40, 46), 0.8)
    res = _choose(kind, maps, waypoint=(0.0, 0.0))
    p = res.collision_probability
    assert p["straight"] == max(p.values()) > 0.99
    assert res.takeover
    assert res.action != "straight"


MIRROR = {"H+1": "right", "H-1": "left", "V-1": "down", "V+1": "up"}


@settings(max_examples=20, deadline=None)
@given(
    kind=st.sampled_from(KINDS),
    side=st.sampled_from(sorted(MIRROR)),
    start=st.integers(18, 70),
    length=st.integers(2, 8),
    p=st.floats(0.3, 0.99),
    waypoint=st.sampled_from([None, (0.0, 0.0)]),
)
def test_obstacle_off_axis_is_never_held_or_turned_into(
    kind: str, side: str, start: int, length: int, p: float, waypoint: tuple[float, float] | None
) -> None:
    """An echo ahead and to starboard: never straight, never right (and mirror images).

    Ranges from 4 m (closer, every trajectory sweeps the echo) to 17 m.
    """
    maps = _maps(kind)
    _put(maps, kind, "C", slice(start, start + length), 0.5 * p)
    _put(maps, kind, side, slice(start, start + length), p)
    res = _choose(kind, maps, waypoint=waypoint)
    assert res.takeover
    assert res.action not in ("straight", MIRROR[side])


def test_2x2_blind_spot_up_does_not_see_a_starboard_echo() -> None:
    """Practical fact 2: on the vertical map 'up' cannot see the horizontal outer beams."""
    base = _maps("2x2")
    echo = [m.copy() for m in base]
    _put(echo, "2x2", "H+1", slice(20, 80), 0.9)
    r0, r1 = _choose("2x2", base), _choose("2x2", echo)
    p0, p1 = r0.collision_probability, r1.collision_probability
    assert p1["up"] == p0["up"]
    assert p1["down"] == p0["down"]
    assert p1["right"] > 0.5
    # the 3-D map has no such blind spot: an up manoeuvre starting inside the starboard
    # sector sees it
    m3 = _maps("3d")
    m3[0][3, 2:4, 20:80] = 0.9
    m3b = _maps("3d")
    assert (
        _choose("3d", m3).collision_probability["up"]
        > _choose("3d", m3b).collision_probability["up"]
    )


# ------------------------------------------------------------------ properties
def _random_maps(kind: str, seed: int) -> list[npt.NDArray[np.float64]]:
    rng = np.random.default_rng(seed)
    maps = _maps(kind)
    for _ in range(int(rng.integers(1, 4))):
        where = str(rng.choice(["C", "H+1", "H-1", "V-1", "V+1"]))
        start = int(rng.integers(15, 80))
        _put(maps, kind, where, slice(start, start + int(rng.integers(1, 6))), rng.uniform(0, 1))
    return maps


@settings(max_examples=25, deadline=None)
@given(
    kind=st.sampled_from(KINDS),
    seed=st.integers(0, 10_000),
    yaw=st.floats(-2.0, 2.0),
    pitch=st.floats(-0.5, 0.5),
)
def test_probabilities_in_unit_interval_and_loss_formula(
    kind: str, seed: int, yaw: float, pitch: float
) -> None:
    res = _choose(kind, _random_maps(kind, seed), waypoint=(yaw, pitch))
    cfg = paper_maker(kind).config
    p, r, c0 = res.collision_probability, res.expected_loss, res.waypoint_cost
    for a in ACTIONS:
        assert 0.0 <= p[a] <= 1.0
        assert 0.0 <= c0[a] <= math.pi * cfg.waypoint_cost_c
        offset = c0[a] if a == "straight" else c0[a] - c0["straight"] + cfg.manoeuvre_cost_cm
        assert r[a] == pytest.approx(offset + cfg.collision_cost_c1 * p[a], abs=1e-12)
    # a* is the argmin of R, up to the documented tie tolerance.
    assert r[res.best_action] <= min(r.values()) + cfg.tie_tolerance * cfg.collision_cost_c1
    if p["straight"] > cfg.risk_tolerance:
        assert res.takeover
        assert res.action == res.best_action
    else:
        assert not res.takeover
        assert res.action == "straight"


def _with(kind: str, **kw: object) -> DecisionMaker:
    return paper_maker(kind, **kw)


@settings(max_examples=15, deadline=None)
@given(
    kind=st.sampled_from(KINDS),
    seed=st.integers(0, 10_000),
    c1=st.sampled_from([1.0, 5.0, 20.0]),
    factor=st.sampled_from([2.0, 10.0]),
    yaw=st.floats(-1.5, 1.5),
)
def test_raising_c1_never_makes_the_chosen_action_riskier(
    kind: str, seed: int, c1: float, factor: float, yaw: float
) -> None:
    """Up to the tie band: the chosen P rises by at most tie_tolerance (f + 1) / (f - 1).

    With a the choice at C1 and b at f C1, both within tie_tolerance C1 (resp. f C1) of
    their minimum loss, R = o + C1 P gives (f - 1) C1 (P_b - P_a) <= tol C1 (f + 1).
    Without ties (tol = 0) this is the plain argmin's monotonicity.
    """
    maps = tuple(_random_maps(kind, seed))
    lo = _with(kind, collision_cost_c1=c1)
    hi = _with(kind, collision_cost_c1=c1 * factor)
    lo.reset()
    hi.reset()
    r_lo, r_hi = lo.choose(maps, SPEED, (yaw, 0.0)), hi.choose(maps, SPEED, (yaw, 0.0))
    p_lo = r_lo.collision_probability[r_lo.best_action]
    p_hi = r_hi.collision_probability[r_hi.best_action]
    band = lo.config.tie_tolerance * (factor + 1.0) / (factor - 1.0)
    assert p_hi <= p_lo + band + 1e-12


@pytest.mark.parametrize("kind", KINDS)
def test_raising_c1_never_makes_the_chosen_action_riskier_without_ties(kind: str) -> None:
    """With no tie band the argmin's chosen P never rises with C1 (the found case included)."""
    cases = [(528, 5.0, 10.0, 0.890625), *((s, 5.0, 10.0, 0.3) for s in range(20))]
    for seed, c1, factor, yaw in cases:
        maps = tuple(_random_maps(kind, seed))
        lo = _with(kind, collision_cost_c1=c1, tie_tolerance=0.0)
        hi = _with(kind, collision_cost_c1=c1 * factor, tie_tolerance=0.0)
        r_lo, r_hi = lo.choose(maps, SPEED, (yaw, 0.0)), hi.choose(maps, SPEED, (yaw, 0.0))
        p_lo = r_lo.collision_probability[r_lo.best_action]
        p_hi = r_hi.collision_probability[r_hi.best_action]
        assert p_hi <= p_lo + 1e-12, (seed, yaw)


@settings(max_examples=15, deadline=None)
@given(
    kind=st.sampled_from(KINDS),
    seed=st.integers(0, 10_000),
    c=st.sampled_from([0.1, 1.0]),
    factor=st.sampled_from([3.0, 30.0]),
    yaw=st.floats(-1.5, 1.5),
)
def test_raising_c_never_chooses_a_worse_heading_cost(
    kind: str, seed: int, c: float, factor: float, yaw: float
) -> None:
    """Raising c never picks an action with a larger (offset) waypoint cost per unit c."""
    maps = tuple(_random_maps(kind, seed))
    lo, hi = _with(kind, waypoint_cost_c=c), _with(kind, waypoint_cost_c=c * factor)
    r_lo, r_hi = lo.choose(maps, SPEED, (yaw, 0.0)), hi.choose(maps, SPEED, (yaw, 0.0))

    def g(res: DecisionResult, cc: float) -> float:
        c0 = res.waypoint_cost
        a = res.best_action
        return float(c0[a] if a == "straight" else c0[a] - c0["straight"]) / cc

    assert g(r_hi, c * factor) <= g(r_lo, c) + 1e-9


@pytest.mark.parametrize("kind", KINDS)
def test_raising_c_favours_the_action_towards_the_waypoint(kind: str) -> None:
    """Echo ahead, a weak one to starboard, waypoint to starboard: c decides the turn."""
    maps = _maps(kind)
    _put(maps, kind, "C", slice(40, 46), 0.8)
    _put(maps, kind, "H+1", slice(30, 33), 0.01)
    waypoint = (math.radians(80.0), 0.0)
    three = ("straight", "left", "right")
    low = _with(kind, waypoint_cost_c=0.01, actions=three).choose(tuple(maps), SPEED, waypoint)
    high = _with(kind, waypoint_cost_c=5.0, actions=three).choose(tuple(maps), SPEED, waypoint)
    assert low.takeover
    assert high.takeover
    assert low.collision_probability["right"] > low.collision_probability["left"]
    assert low.action == "left"
    assert high.action == "right"
    assert high.waypoint_cost["right"] < high.waypoint_cost["left"]


def test_without_waypoint_only_risk_and_manoeuvre_cost_count() -> None:
    dm = _with("3d", manoeuvre_cost_cm=0.5)
    res = dm.choose(tuple(_maps("3d")), SPEED, None)
    assert all(v == 0.0 for v in res.waypoint_cost.values())
    for a in ACTIONS:
        cm = 0.0 if a == "straight" else 0.5
        assert res.expected_loss[a] == pytest.approx(cm + 100.0 * res.collision_probability[a])
    assert res.best_action == "straight"


def test_false_alarm_offset_reading() -> None:
    """Pointing away from the waypoint, straight pays C0^0 and a turn back C0^k - C0^0."""
    dm = _with("3d")
    res = dm.choose(tuple(_maps("3d")), SPEED, (math.radians(-90.0), 0.0))
    c0 = res.waypoint_cost
    assert res.expected_loss["straight"] == pytest.approx(
        c0["straight"] + 100 * res.collision_probability["straight"]
    )
    assert res.expected_loss["left"] < 0.0  # turning back gains on continuing
    assert res.best_action == "left"
    assert not res.takeover
    assert res.action == "straight"


# ------------------------------------------------------------------ takeover
def _ahead(kind: str, p: float) -> tuple[npt.NDArray[np.float64], ...]:
    maps = _maps(kind)
    _put(maps, kind, "C", slice(40, 44), p)
    return tuple(maps)


def test_hysteresis_hold_and_release_band() -> None:
    dm = DecisionMaker(
        paper_3d(),
        DecisionConfig(n_trajectories=6, hold_min_decisions=3, release_factor=0.5),
        np.random.default_rng(0),
    )
    empty = tuple(_maps("3d"))
    first = dm.choose(_ahead("3d", 0.9), SPEED)
    assert first.takeover
    assert dm.in_control
    held = first.action
    for _ in range(2):  # within the hold: keeps control and its action on an empty map
        r = dm.choose(empty, SPEED)
        assert r.takeover
        assert r.action == held
    r = dm.choose(empty, SPEED)  # hold over, risk far below tolerance * factor: release
    assert not r.takeover
    assert r.action == "straight"
    assert not dm.in_control
    # release band: P between tol * factor and tol keeps control once taken
    p_mid = None
    for p in np.linspace(0.01, 0.2, 60):
        pr = dm.choose(_ahead("3d", float(p)), SPEED).collision_probability["straight"]
        dm.reset()
        if 0.06 < pr < 0.09:
            p_mid = float(p)
            break
    assert p_mid is not None
    assert not dm.choose(_ahead("3d", p_mid), SPEED).takeover  # below tol: no takeover
    dm.choose(_ahead("3d", 0.9), SPEED)
    for _ in range(3):
        dm.choose(_ahead("3d", 0.9), SPEED)
    assert dm.choose(_ahead("3d", p_mid), SPEED).takeover  # in the band: keeps control
    dm.reset()
    assert not dm.in_control
    assert not dm.choose(_ahead("3d", p_mid), SPEED).takeover


def test_paper_rule_is_memoryless() -> None:
    dm = _with("3d")
    dm.reset()
    assert dm.choose(_ahead("3d", 0.9), SPEED).takeover
    assert not dm.choose(tuple(_maps("3d")), SPEED).takeover


def test_three_action_vehicle() -> None:
    dm = DecisionMaker(
        paper_2x2(),
        DecisionConfig(actions=("straight", "left", "right"), n_trajectories=5),
        np.random.default_rng(0),
    )
    res = dm.choose(_ahead("2x2", 0.9), SPEED, (0.0, 0.0))
    assert set(res.collision_probability) == {"straight", "left", "right"}
    assert res.takeover
    assert res.action in ("left", "right")


# -------------------------------------------------------------- determinism etc.
def test_same_seed_same_trajectories_and_decisions() -> None:
    cfg = DecisionConfig(n_trajectories=4)
    a = DecisionMaker(paper_3d(), cfg, np.random.default_rng(11))
    b = DecisionMaker(paper_3d(), cfg, np.random.default_rng(11))
    c = DecisionMaker(paper_3d(), cfg, np.random.default_rng(12))
    for k in ACTIONS:
        np.testing.assert_array_equal(a.trajectories(1.0)[k], b.trajectories(1.0)[k])
    assert not np.array_equal(a.trajectories(1.0)["left"], c.trajectories(1.0)["left"])
    assert (a.swept_operator(1.0) != b.swept_operator(1.0)).nnz == 0
    maps = tuple(_random_maps("3d", 3))
    assert a.choose(maps, 1.0).expected_loss == b.choose(maps, 1.0).expected_loss
    # without a generator the config's seed is used
    d = DecisionMaker(paper_3d(), DecisionConfig(n_trajectories=4, trajectory_seed=11))
    np.testing.assert_array_equal(d.trajectories(1.0)["up"], a.trajectories(1.0)["up"])


def test_operator_cache_is_keyed_by_quantised_speed_and_bounded() -> None:
    dm = DecisionMaker(
        paper_2x2(), DecisionConfig(n_trajectories=2, cache_size=2), np.random.default_rng(0)
    )
    op = dm.swept_operator(1.0)
    assert dm.swept_operator(1.04) is op  # same 0.1 m/s step
    assert dm.swept_operator(1.2) is not op
    dm.swept_operator(1.4)
    dm.swept_operator(1.6)  # evicts 1.0
    assert dm.swept_operator(1.0) is not op
    pts = dm.trajectories(1.0)
    assert set(pts) == set(ACTIONS)
    assert pts["left"].shape[0] == 2
    assert pts["left"].shape[2] == 3


def test_zero_speed_scores_every_action_alike() -> None:
    """At rest (below the control speed) every action is the straight trajectory set."""
    dm = _with("3d")
    r0 = dm.choose(tuple(_random_maps("3d", 1)), 0.0)
    assert len(set(r0.collision_probability.values())) == 1
    assert r0.best_action == "straight"
    r1 = dm.choose(tuple(_random_maps("3d", 1)), 1.5)
    assert len(set(r1.collision_probability.values())) > 1


@pytest.mark.parametrize("kind", KINDS)
def test_without_tie_tolerance_best_is_the_plain_argmin(kind: str) -> None:
    maps = _random_maps(kind, 11)
    grids = paper_maker(kind).grids
    cfg = dataclasses.replace(paper_maker(kind).config, tie_tolerance=0.0)
    res = DecisionMaker(grids, cfg, np.random.default_rng(0)).choose(maps, 1.5, (0.3, 0.0))
    r = res.expected_loss
    assert res.best_action == min(ACTIONS, key=lambda a: r[a])


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize(("side", "away"), [("H+1", "left"), ("H-1", "right")])
def test_tied_turns_turn_away_from_the_evidence(kind: str, side: str, away: str) -> None:
    """Echoes far ahead in the centre and to one side: both turns miss them within the
    horizon (a tie at the map's floor), and the avoider turns away from the side echo."""
    maps = _maps(kind)
    _put(maps, kind, "C", slice(84, 86), 0.9)
    _put(maps, kind, side, slice(84, 86), 0.9)
    res = _choose(kind, maps)
    p = res.collision_probability
    assert abs(p["left"] - p["right"]) < 1e-3  # the risk model cannot tell them apart
    assert p["straight"] > max(p["left"], p["right"]) + 1e-2
    assert res.best_action == away


@pytest.mark.parametrize("speed", ["1.5", True, None, float("nan"), -0.1])
def test_a_speed_that_is_not_a_finite_number_is_refused(speed: object) -> None:
    """A string or a bool is not a speed, though float() would take it."""
    dm = paper_maker("3d")
    with pytest.raises(InputError, match="speed_mps must be a finite number >= 0"):
        dm.choose(tuple(_maps("3d")), speed, None)  # type: ignore[arg-type]
