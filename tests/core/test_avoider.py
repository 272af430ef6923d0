"""Behaviour of the avoider alone, on scripted pings (issue 4's behavioural suite)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest

import fewbeam as fb
from fewbeam import Avoider, AvoiderConfig, NavState, Ping, SonarGeometry, Waypoint

GEOMETRY = SonarGeometry.paper_9beam()
BACKGROUND_DB = 60.0
SPEED = 1.5


def _ping(
    rng: np.random.Generator,
    t: float,
    echoes: Sequence[tuple[str, float, float]] = (),
    geometry: SonarGeometry = GEOMETRY,
) -> Ping:
    """Background with Rayleigh fading, plus echoes ``(beam, range_m, excess_db)``."""
    mean = np.full((geometry.n_beams, geometry.n_bins), 10 ** (BACKGROUND_DB / 10))
    for beam, range_m, excess_db in echoes:
        b = int(range_m / geometry.bin_length_m)
        if 0 <= b < geometry.n_bins:
            mean[geometry.beam_index(beam), b] *= 10 ** (excess_db / 10)
    level = 10 * np.log10(mean * rng.standard_exponential(mean.shape))
    return Ping(t, level)


def _nav(t: float) -> NavState:
    return NavState(
        t_s=t, speed_mps=SPEED, yaw_rate_rps=0.0, pitch_rate_rps=0.0, heading_rad=0.0, pitch_rad=0.0
    )


def _approach(
    avoider: Avoider,
    beams: Sequence[str],
    *,
    seed: int = 1,
    start_m: float = 45.0,
    excess_db: float = 20.0,
    warmup: int = 40,
    waypoint: Waypoint | None = None,
) -> list[tuple[float, fb.Decision]]:
    """Warm up on background, then close on an echo in ``beams`` at SPEED; (range, decision)."""
    rng = np.random.default_rng(seed)
    out = []
    for n in range(warmup):
        avoider.step(_ping(rng, 0.1 * n), _nav(0.1 * n), waypoint)
    n = warmup
    r = start_m
    while r > 1.0:
        t = 0.1 * n
        d = avoider.step(_ping(rng, t, [(b, r, excess_db) for b in beams]), _nav(t), waypoint)
        out.append((r, d))
        n += 1
        r -= SPEED * 0.1
    return out


@pytest.mark.parametrize("representation", ["2x2d", "3d"])
def test_strong_echo_ahead_makes_it_manoeuvre_before_10_m(representation: str) -> None:
    av = Avoider(GEOMETRY, AvoiderConfig(representation=representation))
    track = _approach(av, ["C"])
    first = next(r for r, d in track if d.takeover and d.action != "straight")
    assert first > 10.0


@pytest.mark.parametrize("representation", ["2x2d", "3d"])
@pytest.mark.parametrize(
    ("beams", "forbidden"),
    [
        (["C", "H+1"], {"straight", "right"}),  # ahead and to starboard
        (["C", "H-1"], {"straight", "left"}),  # ahead and to port
        (["C", "V-1"], {"straight", "down"}),  # ahead and below
        (["C", "V+1"], {"straight", "up"}),  # ahead and above
    ],
)
def test_echo_ahead_and_to_one_side_never_steers_into_it(
    representation: str, beams: list[str], forbidden: set[str]
) -> None:
    av = Avoider(GEOMETRY, AvoiderConfig(representation=representation))
    track = _approach(av, beams)
    taken = [d.action for r, d in track if d.takeover and r > 3.0]
    assert taken, "the avoider never took over"
    assert not forbidden & set(taken), taken


def test_background_only_rarely_takes_over() -> None:
    """At the default sensitivity fewer than 0.1 % of background pings take over."""
    av = Avoider(GEOMETRY)
    rng = np.random.default_rng(2024)
    n_pings = 4000
    takeovers = 0
    for n in range(n_pings):
        t = 0.1 * n
        takeovers += av.step(_ping(rng, t), _nav(t)).takeover
    assert takeovers <= n_pings * 1e-3


def test_raising_c1_makes_it_turn_earlier() -> None:
    """The avoider takes over at the risk tolerance; it leaves its course when C1 times the
    risk it saves outweighs the manoeuvre's waypoint cost, so a small C1 turns later.

    On the 12 s horizon: over the 17 s of the distance horizon at 1.5 m/s the held
    heading's own drift costs as much as a climb's pitch (the paper's false-alarm offset
    subtracts it from every manoeuvre), and a climb is then free at any C1.
    """

    def first_turn(c1: float) -> float:
        cfg = AvoiderConfig().replace(
            **{"decision.collision_cost_c1": c1, "decision.horizon_min_m": 0.0}
        )
        track = _approach(Avoider(GEOMETRY, cfg), ["C"], excess_db=5.0, waypoint=Waypoint(0.0))
        return next(r for r, d in track if d.action != "straight")

    assert first_turn(100.0) > first_turn(0.3) + 0.5


def test_raising_c_favours_the_waypoint_side() -> None:
    """With an echo ahead and the waypoint to starboard, a higher c turns toward it.

    ``a⁰`` is the held heading here: the helm's own plan would be the turn towards the
    waypoint, which clears the echo by itself and leaves the cost trade-off untested. The
    horizon is the 12 s one: a turn held over the 17 s of the distance horizon overshoots
    the waypoint's bearing, so that its final heading no longer favours it.
    """

    def actions(c: float) -> list[str]:
        cfg = AvoiderConfig().replace(
            **{
                "decision.waypoint_cost_c": c,
                "decision.a0": "hold_heading",
                "decision.horizon_min_m": 0.0,
            }
        )
        wp = Waypoint(math.radians(60.0))
        track = _approach(Avoider(GEOMETRY, cfg), ["C"], waypoint=wp)
        return [d.action for _, d in track if d.takeover]

    low, high = actions(0.01), actions(20.0)
    assert high.count("right") > low.count("right")


def test_uninformative_sensitivity_never_updates_the_map() -> None:
    cfg = AvoiderConfig().replace(**{"measurement.sensitivity_db": 0.0})
    av = Avoider(GEOMETRY, cfg)
    _approach(av, ["C"], start_m=20.0)
    for p in av.occupancy().values():
        np.testing.assert_allclose(p, cfg.prior, rtol=1e-9)


def test_occupancy_and_decision_types() -> None:
    av = Avoider(GEOMETRY, AvoiderConfig(representation="3d"))
    rng = np.random.default_rng(0)
    d = av.step(_ping(rng, 0.0), _nav(0.0))
    assert set(d.collision_probability) == set(av.config.decision.actions)
    assert set(av.occupancy()) == {"3d"}
    assert av.occupancy()["3d"].shape == (5, 5, 219)
    assert d.health.flags & fb.HealthFlag.BACKGROUND_WARMUP
    assert d.health.ok


def test_config_errors_name_the_key() -> None:
    with pytest.raises(fb.ConfigError, match="representation: must be '2x2d' or '3d'"):
        AvoiderConfig(representation="4d")  # type: ignore[arg-type]
    with pytest.raises(fb.ConfigError, match="prior: must lie in"):
        AvoiderConfig(prior=0.5, p_max=0.4)
    with pytest.raises(fb.ConfigError, match=r"gap_reset_s: must be a finite number > 0"):
        AvoiderConfig(gap_reset_s=-1.0)
    with pytest.raises(fb.ConfigError, match="dead_beam_pings: must be an integer >= 1"):
        AvoiderConfig(dead_beam_pings=0)
    with pytest.raises(fb.ConfigError, match="no such avoider setting"):
        AvoiderConfig().replace(colour="red")
    with pytest.raises(fb.ConfigError, match=r"measurement\.nonsense: no such setting"):
        AvoiderConfig().replace(**{"measurement.nonsense": 1})
    with pytest.raises(fb.ConfigError, match="decision"):
        AvoiderConfig().replace(**{"decision.c_d": 2.0})
