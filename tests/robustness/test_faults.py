"""Fault injection into :meth:`fewbeam.Avoider.step`: one test per fault (issue 8).

Every test injects one fault and checks the documented behaviour (``docs/robustness.md``)
and the health flag, and, through :func:`check`, the invariants every decision keeps: no
exception, an action of the configuration, finite collision probabilities in [0, 1],
finite expected losses, and a map of probabilities in [0, 1].
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from fewbeam import Avoider, AvoiderConfig, NavState, Ping, SonarGeometry, Waypoint
from fewbeam.avoider import Decision, HealthFlag
from fewbeam.decision import DecisionConfig
from fewbeam.errors import ConfigError, NavStateError, PingError
from fewbeam.measurement import MeasurementModel

G = SonarGeometry.cross(3, n_bins=40)
BG_DB = 60.0
DT = G.ping_interval_s

#: Navigation that makes the motion model the identity (no motion, no spread).
STILL = dict(
    speed_mps=0.0,
    speed_std_mps=0.0,
    sway_mps=0.0,
    sway_std_mps=0.0,
    heave_mps=0.0,
    heave_std_mps=0.0,
    yaw_rate_rps=0.0,
    yaw_rate_std_rps=0.0,
    pitch_rate_rps=0.0,
    pitch_rate_std_rps=0.0,
)


def levels(rng: np.random.Generator, g: SonarGeometry = G) -> np.ndarray:
    """Rayleigh-faded background at BG_DB."""
    return BG_DB + 10 * np.log10(rng.standard_exponential((g.n_beams, g.n_bins)))


def nav(t: float, **kw: Any) -> NavState:
    return NavState(t_s=t, **({"speed_mps": 1.5, "heading_rad": 0.0} | kw))


def still(t: float) -> NavState:
    return NavState(t_s=t, **STILL)


_AVOIDERS: dict[AvoiderConfig, Avoider] = {}


def fresh(cfg: AvoiderConfig | None = None) -> Avoider:
    """A reset avoider; one per configuration, so that its motion operators stay cached."""
    cfg = AvoiderConfig() if cfg is None else cfg
    if cfg not in _AVOIDERS:
        _AVOIDERS[cfg] = Avoider(G, cfg)
    av = _AVOIDERS[cfg]
    av.reset()
    return av


def warm(
    cfg: AvoiderConfig | None = None, n: int = 25, seed: int = 0
) -> tuple[Avoider, np.random.Generator, float]:
    """A reset avoider past the background warm-up; returns it, the rng and the last time."""
    av = fresh(cfg)
    g = G
    rng = np.random.default_rng(seed)
    for k in range(n):
        check(av, av.step(Ping(k * DT, levels(rng, g)), nav(k * DT)))
    return av, rng, (n - 1) * DT


def check(av: Avoider, d: Decision) -> Decision:
    """The invariants of every decision, whatever the input."""
    actions = av.config.decision.actions
    assert isinstance(d, Decision)
    assert d.action in actions
    assert d.best_action in actions
    assert math.isfinite(d.t_s)
    assert set(d.collision_probability) == set(actions) == set(d.expected_loss)
    for a in actions:
        p, loss = d.collision_probability[a], d.expected_loss[a]
        assert math.isfinite(p), (a, p)
        assert 0.0 <= p <= 1.0, (a, p)
        assert math.isfinite(loss), (a, loss)
    for grid in av.occupancy().values():
        assert np.isfinite(grid).all()
        assert (grid >= 0).all()
        assert (grid <= 1).all()
    assert len(d.health.messages) >= bin(int(d.health.flags)).count("1")
    return d


def has(d: Decision, flag: HealthFlag) -> bool:
    return flag in d.health.flags and flag.name in d.health.names()


def snapshot(av: Avoider) -> dict[str, np.ndarray]:
    return {k: v.copy() for k, v in av.occupancy().items()}


def same_map(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def echo_map(n_pings: int = 12, excess_db: float = 25.0) -> tuple[Avoider, float]:
    """A still avoider that has seen a strong echo in the centre beam at 10 m."""
    av = fresh()
    rng = np.random.default_rng(3)
    t = 0.0
    for k in range(25):
        t = k * DT
        av.step(Ping(t, levels(rng)), still(t))
    b = int(10.0 / G.bin_length_m)
    for _ in range(n_pings):
        t += DT
        lv = levels(rng)
        lv[G.beam_index("C"), b] = BG_DB + excess_db
        check(av, av.step(Ping(t, lv), still(t)))
    return av, t


# ---------------------------------------------------------------------- levels
def test_nan_in_some_bins_is_missing_and_the_rest_is_used() -> None:
    av, rng, t = warm()
    lv = levels(rng)
    lv[1, 5:15] = np.nan
    lv[3, 0] = np.nan
    d = check(av, av.step(Ping(t + DT, lv), nav(t + DT)))
    assert has(d, HealthFlag.LEVELS_MISSING)
    assert d.health.n_missing == 11
    assert not has(d, HealthFlag.BLIND)  # the finite samples were used
    assert d.health.ok


def test_nan_whole_beam_is_missing() -> None:
    av, rng, t = warm()
    lv = levels(rng)
    lv[G.beam_index("H+1")] = np.nan
    d = check(av, av.step(Ping(t + DT, lv), nav(t + DT)))
    assert has(d, HealthFlag.LEVELS_MISSING)
    assert d.health.n_missing == G.n_bins


@pytest.mark.parametrize("bad", [np.inf, -np.inf, 1e6, -1e6, 301.0, -151.0])
def test_infinite_or_out_of_range_levels_are_invalid(bad: float) -> None:
    av, rng, t = warm()
    lv = levels(rng)
    lv[0, :7] = bad
    d = check(av, av.step(Ping(t + DT, lv), nav(t + DT)))
    assert has(d, HealthFlag.LEVELS_INVALID)
    assert d.health.n_invalid == 7
    assert not d.health.ok


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, 1e300])
def test_whole_pings_unusable_make_the_avoider_blind(bad: float) -> None:
    av, _, t = warm()
    lv = np.full((G.n_beams, G.n_bins), bad)
    n_blind = int(av.config.blind_after_s / DT) + 1
    for k in range(1, n_blind + 1):
        d = check(av, av.step(Ping(t + k * DT, lv), nav(t + k * DT)))
    assert has(d, HealthFlag.BLIND)
    assert has(d, HealthFlag.LEVELS_MISSING if math.isnan(bad) else HealthFlag.LEVELS_INVALID)


# ---------------------------------------------------------------- shape, dtype
@pytest.mark.parametrize("shape", [(G.n_beams - 1, G.n_bins), (G.n_beams, G.n_bins + 1), (1, 1)])
def test_wrong_shape_is_malformed_but_time_moves_on(shape: tuple[int, int]) -> None:
    av, rng, t = warm()
    d = check(av, av.step(Ping(t + DT, np.full(shape, BG_DB)), nav(t + DT)))
    assert has(d, HealthFlag.PING_MALFORMED)
    assert str(shape) in " ".join(d.health.messages)
    assert d.t_s == t + DT  # the ping's time is good: the map was propagated to it
    d = check(av, av.step(Ping(t + 2 * DT, levels(rng)), nav(t + 2 * DT)))
    assert d.health.ok
    assert not has(d, HealthFlag.PING_MALFORMED)


NOT_PINGS: list[object] = [
    None,
    "ping",
    3.0,
    {"t_s": 0.0, "level_db": np.zeros((5, 40))},
    np.zeros((5, 40)),  # a bare array: no time, so not used (documented)
    [[60.0] * 40] * 5,
    np.full((5, 40), "60"),
    np.full((5, 40), 60 + 1j),
    np.array([[object()] * 40] * 5, dtype=object),
    np.zeros((5, 40), dtype=[("a", "f8")]),
]


@pytest.mark.parametrize("ping", NOT_PINGS, ids=lambda p: type(p).__name__)
def test_anything_but_a_ping_is_malformed_and_the_map_is_kept(ping: object) -> None:
    av, _, t = warm()
    before = snapshot(av)
    d = check(av, av.step(ping, nav(t)))
    assert has(d, HealthFlag.PING_MALFORMED)
    assert type(ping).__name__ in d.health.messages[0]
    assert d.t_s == t  # no time in it: the decision is made again at the last ping's time
    assert same_map(before, snapshot(av))


@pytest.mark.parametrize(
    "level",
    [np.full((5, 40), "x"), np.full((5, 40), 1j), np.array([[object()]], dtype=object), []],
    ids=["strings", "complex", "object", "empty"],
)
def test_ping_itself_rejects_bad_dtypes(level: object) -> None:
    with pytest.raises(PingError, match="level_db"):
        Ping(0.0, level)  # type: ignore[arg-type]


def test_a_stream_of_non_pings_goes_blind() -> None:
    av, _, t = warm()
    n = int(av.config.blind_after_s / DT) + 1
    for _ in range(n):
        d = check(av, av.step(object(), nav(t)))
    assert has(d, HealthFlag.BLIND)
    assert has(d, HealthFlag.PING_MALFORMED)


# ---------------------------------------------------------------- dead, stuck
def _dead_beam_run(make_row: Any) -> tuple[Avoider, list[Decision]]:
    av, rng, t = warm()
    beam = G.beam_index("V-1")
    out = []
    for k in range(1, av.config.dead_beam_pings + 3):
        lv = levels(rng)
        lv[beam] = make_row(rng)
        out.append(check(av, av.step(Ping(t + k * DT, lv), nav(t + k * DT))))
    return av, out


FIXED_ROW = BG_DB + 10 * np.log10(np.random.default_rng(9).standard_exponential(G.n_bins))


@pytest.mark.parametrize(
    "make_row",
    [
        lambda rng: np.zeros(G.n_bins),  # zeros
        lambda rng: np.full(G.n_bins, 75.0),  # constant
        lambda rng: np.full(G.n_bins, np.nan),  # all missing
        lambda rng: FIXED_ROW,  # stuck: the same row ping after ping
    ],
    ids=["zeros", "constant", "missing", "stuck"],
)
def test_dead_or_stuck_beam_is_left_out(make_row: Any) -> None:
    av, ds = _dead_beam_run(make_row)
    n = av.config.dead_beam_pings
    assert not any(has(d, HealthFlag.BEAM_DEAD) for d in ds[: n - 2])
    assert all(has(d, HealthFlag.BEAM_DEAD) and d.health.dead_beams == ("V-1",) for d in ds[n:])


def test_dead_beam_comes_back() -> None:
    av, ds = _dead_beam_run(lambda rng: np.zeros(G.n_bins))
    assert has(ds[-1], HealthFlag.BEAM_DEAD)
    rng = np.random.default_rng(5)
    t = ds[-1].t_s + DT
    d = check(av, av.step(Ping(t, levels(rng)), nav(t)))
    assert not has(d, HealthFlag.BEAM_DEAD)


def test_saturated_samples_are_flagged_and_used() -> None:
    # The saturation path alone: boat-noise rejection (on by default) reads the estimate
    # five pings after its warm-up, when one beam of this fan is still 3 dB low, as noise.
    cfg = AvoiderConfig(
        measurement=MeasurementModel(saturation_db=80.0), boat_noise_rejection=False
    )
    av, rng, t = warm(cfg)
    lv = levels(rng)
    lv[G.beam_index("C"), 20:30] = 80.0
    d = check(av, av.step(Ping(t + DT, lv), nav(t + DT)))
    assert has(d, HealthFlag.SATURATED)
    assert d.health.n_saturated == 10
    assert d.health.ok  # informational: a censored sample still says "something is there"
    assert max(float(o.max()) for o in av.occupancy().values()) > 100 * av.config.prior


def test_saturated_whole_ping_is_flagged() -> None:
    cfg = AvoiderConfig(measurement=MeasurementModel(saturation_db=80.0))
    av, _, t = warm(cfg)
    lv = np.full((G.n_beams, G.n_bins), 95.0)
    d = check(av, av.step(Ping(t + DT, lv), nav(t + DT)))
    assert has(d, HealthFlag.SATURATED)
    assert d.health.n_saturated == G.n_beams * G.n_bins


# ------------------------------------------------------------------------ time
def test_duplicate_ping_is_ignored() -> None:
    av, rng, t = warm()
    p = Ping(t + DT, levels(rng))
    check(av, av.step(p, nav(t + DT)))
    before = snapshot(av)
    d = check(av, av.step(p, nav(t + DT)))
    assert has(d, HealthFlag.PING_DUPLICATE)
    assert same_map(before, snapshot(av))
    assert d.t_s == t + DT


def test_resent_ping_under_a_new_time_does_not_count_twice() -> None:
    a, rng, t = warm()
    b = Avoider(G)  # a second avoider: warm it alike
    rng_b = np.random.default_rng(0)
    for k in range(25):
        b.step(Ping(k * DT, levels(rng_b)), nav(k * DT))
    lv = levels(rng)
    lv[G.beam_index("C"), 30] = BG_DB + 25  # evidence that must not be counted twice
    for av in (a, b):
        check(av, av.step(Ping(t + DT, lv), nav(t + DT)))
    d = check(a, a.step(Ping(t + 2 * DT, lv), nav(t + 2 * DT)))
    assert has(d, HealthFlag.PING_DUPLICATE)
    # b is only propagated to the same time (a ping it cannot use): the maps agree.
    check(b, b.step(Ping(t + 2 * DT, np.zeros((1, 1))), nav(t + 2 * DT)))
    assert all(np.allclose(a.occupancy()[k], b.occupancy()[k]) for k in a.occupancy())


def test_ping_out_of_order_is_ignored() -> None:
    av, rng, t = warm()
    before = snapshot(av)
    d = check(av, av.step(Ping(t - 3 * DT, levels(rng)), nav(t - 3 * DT)))
    assert has(d, HealthFlag.TIME_BACKWARDS)
    assert same_map(before, snapshot(av))
    assert "ignored" in d.health.messages[0]
    assert d.t_s == t
    d = check(av, av.step(Ping(t + DT, levels(rng)), nav(t + DT)))
    assert d.health.ok


def test_clock_jump_back_restarts_on_the_new_clock() -> None:
    av, rng, t = warm()
    d = check(av, av.step(Ping(t + 100.0, levels(rng)), nav(t + 100.0)))  # jump forward
    assert has(d, HealthFlag.TIME_GAP)
    assert "reset" in " ".join(d.health.messages)
    d = check(av, av.step(Ping(0.5, levels(rng)), nav(0.5)))  # and back
    assert has(d, HealthFlag.TIME_BACKWARDS)
    assert "clock jumped back" in d.health.messages[0]
    for grid in av.map.grids:
        assert np.allclose(grid.probability(), av.config.prior)
    # Before the fix every later ping was "older than the last one" and ignored for ever.
    for k in range(1, 30):
        d = check(av, av.step(Ping(0.5 + k * DT, levels(rng)), nav(0.5 + k * DT)))
    assert d.health.ok
    assert not has(d, HealthFlag.TIME_BACKWARDS)


def test_gap_ages_the_map_toward_the_prior() -> None:
    """With still navigation the motion model is the identity: only the aging acts."""
    av, t = echo_map()
    lo_before = {g.grid.kind: g.log_odds.copy() for g in av.map.grids}
    tau = 1.5
    d = check(av, av.step(Ping(t + tau, np.zeros((1, 1))), still(t + tau)))
    assert has(d, HealthFlag.TIME_GAP)
    assert "aged" in " ".join(d.health.messages)
    factor = math.exp(-(tau - DT) / av.config.aging_time_constant_s)
    for g in av.map.grids:
        lo0 = g.prior_log_odds
        before = lo_before[g.grid.kind]
        np.testing.assert_allclose(g.log_odds, lo0 + (before - lo0) * factor, atol=1e-12)
        peak = np.unravel_index(np.argmax(before), before.shape)
        assert abs(g.log_odds[peak] - lo0) < abs(before[peak] - lo0)  # closer to the prior


def test_short_gap_without_pings_does_not_age() -> None:
    av, t = echo_map()
    before = snapshot(av)
    d = check(av, av.step(Ping(t + 2 * DT, np.zeros((1, 1))), still(t + 2 * DT)))
    assert not has(d, HealthFlag.TIME_GAP)
    assert same_map(before, snapshot(av))


def test_long_gap_resets_to_the_prior() -> None:
    av, t = echo_map()
    d = check(av, av.step(Ping(t + 30.0, np.zeros((1, 1))), still(t + 30.0)))
    assert has(d, HealthFlag.TIME_GAP)
    for grid in av.map.grids:
        assert np.allclose(grid.probability(), av.config.prior)


def test_an_obstacle_seen_is_still_avoided_when_pings_turn_bad() -> None:
    """The safe fallback: the decision is made on the map as it stands (no takeover lost)."""
    av = fresh()
    rng = np.random.default_rng(4)
    for k in range(25):
        av.step(Ping(k * DT, levels(rng)), nav(k * DT))
    t, r = 24 * DT, 16.0
    while r > 6.0:
        t, r = t + DT, r - 1.5 * DT
        lv = levels(rng)
        b = int(r / G.bin_length_m)
        lv[G.beam_index("C"), b - 1 : b + 2] = BG_DB + 30.0
        d = check(av, av.step(Ping(t, lv), nav(t)))
    assert d.takeover
    for bad in (None, object(), np.zeros((5, 40)), "ping"):
        d2 = check(av, av.step(bad, nav(t)))
        assert has(d2, HealthFlag.PING_MALFORMED)
        assert d2.takeover
        assert d2.action == d.action
        assert d2.collision_probability == d.collision_probability


# ------------------------------------------------------------------ navigation
def test_nav_missing_falls_back_to_wide_motion() -> None:
    av, rng, t = warm()
    d = check(av, av.step(Ping(t + DT, levels(rng)), None))
    assert has(d, HealthFlag.NAV_MISSING)
    assert "wide" in d.health.messages[0]


@pytest.mark.parametrize("bad", [{"speed_mps": 1.5}, "nav", 1.5, np.zeros(3), object()])
def test_nav_not_a_navstate_is_ignored(bad: object) -> None:
    av, rng, t = warm()
    d = check(av, av.step(Ping(t + DT, levels(rng)), bad))  # type: ignore[arg-type]
    assert has(d, HealthFlag.NAV_MISSING)
    assert type(bad).__name__ in d.health.messages[0]


def test_nav_stale() -> None:
    av, rng, t = warm()
    d = check(av, av.step(Ping(t + DT, levels(rng)), nav(t + DT - 3.0)))
    assert has(d, HealthFlag.NAV_STALE)
    assert "old" in d.health.messages[0]


def test_nav_from_the_future_is_implausible() -> None:
    av, rng, t = warm()
    d = check(av, av.step(Ping(t + DT, levels(rng)), nav(t + 60.0)))
    assert has(d, HealthFlag.NAV_IMPLAUSIBLE)
    assert "ahead" in d.health.messages[0]


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("speed_mps", -3.0),
        ("speed_mps", 50.0),
        ("speed_mps", 1e300),
        ("yaw_rate_rps", 10.0),
        ("pitch_rate_rps", -10.0),
        ("sway_mps", 40.0),
        ("heave_mps", -1e200),
        ("speed_std_mps", 1e300),  # crashed the propagator's int cast before the fix
        ("sway_std_mps", 1e6),
        ("yaw_rate_std_rps", 1e9),
    ],
)
def test_nav_implausible_falls_back_to_wide_motion(field: str, value: float) -> None:
    av, rng, t = warm()
    d = check(av, av.step(Ping(t + DT, levels(rng)), nav(t + DT, **{field: value})))
    assert has(d, HealthFlag.NAV_IMPLAUSIBLE)
    assert field in d.health.messages[0]
    assert d.health.messages[0].endswith("wide distributions")


def test_nav_nan_is_rejected_by_navstate() -> None:
    with pytest.raises(NavStateError, match="speed_mps must be finite"):
        NavState(t_s=0.0, speed_mps=math.nan)


# -------------------------------------------------------------------- waypoint
@pytest.mark.parametrize(
    ("wp", "heading"),
    [
        (Waypoint(None), 0.0),  # type: ignore[arg-type]
        (Waypoint("north"), 0.0),  # type: ignore[arg-type]
        (Waypoint(math.nan), 0.0),
        (Waypoint(0.3, math.inf), 0.0),
        (Waypoint(0.3), None),  # a waypoint but no heading in the navigation
        ((0.3, 0.0), 0.0),  # not a Waypoint
    ],
    ids=["none", "str", "nan", "inf-pitch", "no-nav-heading", "tuple"],
)
def test_waypoint_without_heading_is_ignored(wp: object, heading: float | None) -> None:
    av, rng, t = warm()
    d = check(
        av,
        av.step(Ping(t + DT, levels(rng)), nav(t + DT, heading_rad=heading), wp),  # type: ignore[arg-type]
    )
    assert has(d, HealthFlag.WAYPOINT_UNUSABLE)


# ------------------------------------------------------------------ background
@pytest.mark.parametrize(
    "background",
    [
        None,
        np.full((5, 40), np.nan),
        np.full((5, 40), np.inf),
        np.full((5, 40), 60 + 1j),  # ComplexWarning before the fix
        np.full((4, 40), 60.0),
        "sixty",
        [10**400] * 40,  # OverflowError before the fix
    ],
    ids=["none", "nan", "inf", "complex", "shape", "str", "overflow"],
)
def test_model_background_malformed_uses_the_estimate(background: object) -> None:
    av, rng, t = warm(AvoiderConfig(background="model"))
    d = check(av, av.step(Ping(t + DT, levels(rng)), nav(t + DT), background_db=background))  # type: ignore[arg-type]
    assert has(d, HealthFlag.BACKGROUND_INVALID)


def test_boat_noise_beam_and_a_missing_beam() -> None:
    """Regression: an all-NaN beam made ``nanmedian`` warn (an error under -W error)."""
    av, rng, t = warm(AvoiderConfig(boat_noise_rejection=True))
    lv = levels(rng)
    lv[0] = np.nan
    lv[G.beam_index("C")] += 12.0  # broadband noise over the whole beam
    d = check(av, av.step(Ping(t + DT, lv), nav(t + DT)))
    assert has(d, HealthFlag.BEAM_NOISE)
    assert d.health.noisy_beams == ("C",)
    assert has(d, HealthFlag.LEVELS_MISSING)


# ----------------------------------------------------------------------- config
@pytest.mark.parametrize(
    ("changes", "key"),
    [
        ({"decision.collision_cost_c1": -1.0}, "collision_cost_c1"),
        ({"decision.waypoint_cost_c": -0.5}, "waypoint_cost_c"),
        ({"decision.manoeuvre_cost_cm": -1.0}, "manoeuvre_cost_cm"),
        ({"decision.c_d": 1.5}, "c_d"),
        ({"decision.c_d": -0.1}, "c_d"),
        ({"decision.risk_tolerance": 1.0}, "risk_tolerance"),
        ({"prior": 0.9999}, "prior"),
        ({"prior": 1e-9}, "prior"),
        ({"p_min": 0.0}, "p_min"),
        ({"representation": "4d"}, "representation"),
        ({"background": "guess"}, "background"),
        ({"nav_max_age_s": -1.0}, "nav_max_age_s"),
        ({"gap_reset_s": math.nan}, "gap_reset_s"),
        ({"dead_beam_pings": 0}, "dead_beam_pings"),
        ({"measurement.sensitivity_db": -4.0}, "sensitivity_db"),
        ({"horizon": 3.0}, "horizon"),
    ],
)
def test_nonsense_config_is_rejected_naming_the_key(changes: dict[str, object], key: str) -> None:
    with pytest.raises(ConfigError, match=key):
        AvoiderConfig().replace(**changes)


def test_horizon_beyond_the_map_is_rejected_at_construction() -> None:
    cfg = AvoiderConfig(decision=DecisionConfig(horizon_s=60.0))
    with pytest.raises(ConfigError, match="horizon_s"):
        Avoider(G, cfg)


@pytest.mark.parametrize("bad", [None, "x", 3], ids=["none", "str", "int"])
def test_avoider_rejects_a_bad_geometry(bad: object) -> None:
    with pytest.raises(ConfigError, match="geometry must be a SonarGeometry"):
        Avoider(bad)  # type: ignore[arg-type]


def test_huge_finite_headings_do_not_overflow_the_waypoint() -> None:
    """Regression (found by the 10,000-example fuzz run): 1e308 - (-1e308) is inf."""
    av, rng, t = warm()
    d = check(
        av,
        av.step(Ping(t + DT, levels(rng)), nav(t + DT, heading_rad=-1e308), Waypoint(1e308)),
    )
    assert not has(d, HealthFlag.WAYPOINT_UNUSABLE)
