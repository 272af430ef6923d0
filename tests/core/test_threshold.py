"""The hand-written threshold avoider: its rule on scripted pings, and robustness."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest

from fewbeam import Ping, SonarGeometry
from fewbeam.avoider import HealthFlag
from fewbeam.errors import ConfigError
from fewbeam.threshold import ThresholdAvoider, ThresholdConfig

GEOMETRY = SonarGeometry.paper_9beam()
BACKGROUND_DB = 60.0
WARMUP = 25  # pings of background before any echo (the estimator needs 20)


def _ping(
    rng: np.random.Generator,
    t: float,
    echoes: Sequence[tuple[str, float, float]] = (),
    geometry: SonarGeometry = GEOMETRY,
) -> Ping:
    """Rayleigh-faded background plus echoes ``(beam, range_m, excess_db)`` (mean levels)."""
    mean = np.full((geometry.n_beams, geometry.n_bins), 10 ** (BACKGROUND_DB / 10))
    for beam, range_m, excess_db in echoes:
        b = int(range_m / geometry.bin_length_m)
        mean[geometry.beam_index(beam), b] *= 10 ** (excess_db / 10)
    return Ping(t, 10 * np.log10(mean * rng.standard_exponential(mean.shape)))


def _fly(
    av: ThresholdAvoider,
    rng: np.random.Generator,
    echoes: Sequence[tuple[str, float, float]],
    n: int,
    t0: float = 0.0,
) -> list[str]:
    """Actions over ``n`` pings with the same echoes, after a quiet warm-up."""
    actions = []
    g = av.geometry
    for k in range(n):
        t = t0 + 0.1 * k
        d = av.step(_ping(rng, t, echoes if k >= WARMUP else (), g))
        assert d.takeover == (d.action != "straight")
        actions.append(d.action)
    return actions[WARMUP:]


@pytest.mark.parametrize(
    ("bright", "away"), [("H-1", "right"), ("H-2", "right"), ("H+1", "left"), ("H+2", "left")]
)
def test_turns_away_from_the_brighter_side(bright: str, away: str) -> None:
    av = ThresholdAvoider(GEOMETRY)
    # An obstacle 12 m ahead, in the centre beam and leaking more into one side.
    echoes = [("C", 12.0, 35.0), (bright, 12.0, 30.0)]
    actions = _fly(av, np.random.default_rng(1), echoes, WARMUP + 5)
    assert actions[0] == away
    assert set(actions) == {away}


def test_holds_the_side_until_clear_for_n_pings_then_releases() -> None:
    cfg = ThresholdConfig(clear_pings=8)
    av = ThresholdAvoider(GEOMETRY, cfg)
    rng = np.random.default_rng(2)
    for k in range(WARMUP):
        av.step(_ping(rng, 0.1 * k))
    t = 0.1 * WARMUP
    on = av.step(_ping(rng, t, [("C", 10.0, 35.0), ("H+1", 10.0, 30.0)]))
    assert (on.action, on.takeover) == ("left", True)
    # The echo moves to the side beam only (the turn took it out of the centre beam):
    # the side is held, whatever the side beams say, for clear_pings pings.
    held = [av.step(_ping(rng, t + 0.1 * (k + 1), [("H-1", 10.0, 40.0)])).action for k in range(8)]
    assert held[:-1] == ["left"] * 7
    assert held[-1] == "straight"


def test_echoes_beyond_the_range_or_below_the_threshold_do_not_trigger() -> None:
    av = ThresholdAvoider(GEOMETRY)
    rng = np.random.default_rng(3)
    far = _fly(av, rng, [("C", 30.0, 40.0)], WARMUP + 20)
    assert set(far) == {"straight"}
    av.reset()
    faint = _fly(av, rng, [("C", 10.0, 3.0)], WARMUP + 20)
    assert set(faint) == {"straight"}


def test_quiet_background_gives_no_false_trigger_over_a_minute() -> None:
    av = ThresholdAvoider(GEOMETRY)
    actions = _fly(av, np.random.default_rng(4), [], WARMUP + 600)
    assert set(actions) == {"straight"}


def test_without_side_beams_it_turns_vertically_or_to_starboard() -> None:
    vertical = ThresholdAvoider(GEOMETRY, ThresholdConfig(actions=("straight", "up", "down")))
    up = _fly(vertical, np.random.default_rng(5), [("C", 10.0, 35.0), ("V-1", 10.0, 30.0)], 30)
    assert up[0] == "up"
    single = SonarGeometry.single_beam()
    av = ThresholdAvoider(single)
    rng = np.random.default_rng(6)
    actions = []
    for k in range(30):
        mean = np.full((1, single.n_bins), 10 ** (BACKGROUND_DB / 10))
        if k >= WARMUP:
            mean[0, int(10.0 / single.bin_length_m)] *= 10**3.5
        ping = Ping(0.1 * k, 10 * np.log10(mean * rng.standard_exponential(mean.shape)))
        actions.append(av.step(ping).action)
    assert actions[WARMUP] == "right"


def test_a_supplied_background_is_used_and_a_malformed_one_flagged() -> None:
    av = ThresholdAvoider(GEOMETRY)
    rng = np.random.default_rng(7)
    bg = np.full((GEOMETRY.n_beams, GEOMETRY.n_bins), BACKGROUND_DB)
    # With the model's background there is no warm-up: the first ping can trigger.
    d = av.step(_ping(rng, 0.0, [("C", 8.0, 35.0), ("H-1", 8.0, 30.0)]), background_db=bg)
    assert d.action == "right"
    assert not d.health.flags & HealthFlag.BACKGROUND_WARMUP
    d = av.step(_ping(rng, 0.1), background_db=np.zeros((2, 2)))
    assert d.health.flags & HealthFlag.BACKGROUND_INVALID


def test_interface_of_the_closed_loop() -> None:
    av = ThresholdAvoider(GEOMETRY)
    assert av.geometry is GEOMETRY
    assert av.config == ThresholdConfig()
    assert dict(av.occupancy()) == {}
    d = av.step(_ping(np.random.default_rng(8), 0.0), None, None)
    assert set(d.collision_probability) == set(av.config.actions)
    assert all(math.isnan(p) for p in d.collision_probability.values())
    assert d.health.flags & HealthFlag.BACKGROUND_WARMUP


class _Weird:
    t_s = 0.0
    level_db = np.zeros((9, 219))


@pytest.mark.parametrize(
    ("ping", "flag"),
    [
        (None, HealthFlag.PING_MALFORMED),
        ("ping", HealthFlag.PING_MALFORMED),
        (_Weird(), HealthFlag.PING_MALFORMED),
        (Ping(10.0, np.zeros((9, 10))), HealthFlag.PING_MALFORMED),
        (Ping(10.0, np.full((9, 219), np.nan)), HealthFlag.LEVELS_MISSING),
        (Ping(10.0, np.full((9, 219), np.inf)), HealthFlag.LEVELS_INVALID),
        (Ping(10.0, np.full((9, 219), 1e9)), HealthFlag.LEVELS_INVALID),
        (Ping(10.0, np.full((9, 219), -1e9)), HealthFlag.LEVELS_INVALID),
        (Ping(2.0, np.full((9, 219), 60.0)), HealthFlag.TIME_BACKWARDS),
        (Ping(2.5, np.full((9, 219), 60.0)), HealthFlag.PING_DUPLICATE),
    ],
)
def test_never_raises_on_bad_pings_and_keeps_its_command(ping: object, flag: HealthFlag) -> None:
    av = ThresholdAvoider(GEOMETRY)
    rng = np.random.default_rng(9)
    for k in range(WARMUP):
        av.step(_ping(rng, 0.1 * k))
    turning = av.step(_ping(rng, 0.1 * WARMUP, [("C", 10.0, 35.0), ("H+1", 10.0, 30.0)]))
    assert turning.action == "left"
    d = av.step(ping)
    assert d.health.flags & flag
    assert not d.health.ok or flag in (HealthFlag.LEVELS_MISSING,)
    assert d.action == "left"  # a turn in progress goes on
    after = av.step(_ping(rng, 20.0))  # and a good ping afterwards is used again
    assert after.health.flags & HealthFlag.PING_MALFORMED == 0


def test_fuzzed_pings_never_raise() -> None:
    av = ThresholdAvoider(GEOMETRY)
    rng = np.random.default_rng(10)
    specials = np.array([np.nan, np.inf, -np.inf, 1e300, -1e300, 0.0, 400.0])
    t = 0.0
    for _ in range(300):
        t += float(rng.choice([0.1, 0.0, -0.05, 3.0]))
        level = 60 + 10 * np.log10(rng.standard_exponential((9, 219)))
        mask = rng.random(level.shape) < 0.05
        level[mask] = rng.choice(specials, size=int(mask.sum()))
        options = [None, np.full((9, 219), 60.0), np.full((9, 219), np.nan), "x", np.ones(3)]
        bg = options[int(rng.integers(len(options)))]
        d = av.step(Ping(max(t, 0.0), level), background_db=bg)  # type: ignore[arg-type]
        assert d.action in av.config.actions


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"range_m": 0.0}, "range_m"),
        ({"threshold_db": -1.0}, "threshold_db"),
        ({"threshold_db": math.nan}, "threshold_db"),
        ({"clear_pings": 0}, "clear_pings"),
        ({"clear_pings": 2.5}, "clear_pings"),
        ({"actions": ("straight", "left")}, "actions"),
        ({"actions": ("left", "right")}, "actions"),
        ({"actions": ("straight", "sideways")}, "actions"),
        ({"max_level_db": -200.0}, "max_level_db"),
    ],
)
def test_config_errors_name_the_key(kwargs: dict[str, object], key: str) -> None:
    with pytest.raises(ConfigError, match=rf"^{key}: "):
        ThresholdConfig(**kwargs)  # type: ignore[arg-type]


def test_construction_checks_its_arguments() -> None:
    with pytest.raises(ConfigError, match="geometry must be a SonarGeometry"):
        ThresholdAvoider("sonar")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="config must be a ThresholdConfig"):
        ThresholdAvoider(GEOMETRY, {"range_m": 10})  # type: ignore[arg-type]
