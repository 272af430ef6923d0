"""The ping simulator: energy, geometry of reverberation, boats, fading, cache, errors."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.stats import theilslopes

from fewbeam import Ping
from fewbeam.acoustics import piston_beam_pattern, sphere_target_strength_db, transmission_loss_db
from fewbeam.errors import InputError
from fewbeam.simulate import CountsConverter, PingSimulator, Pose, SonarAcoustics
from fewbeam.sonar import SonarGeometry
from fewbeam.world import Boat, Seafloor, Sphere, Surface, Water, World, claytor_world

GEOMETRY = SonarGeometry.paper_9beam()
ALTITUDE_M = 17.0
DEPTH_M = 10.0


def _bright_claytor(seed: int, **kw: object) -> World:
    """The field-trial world with the float at ``TetheredFloat``'s default −27 dB, bright
    enough to follow in every ping (the re-enactment's calibrated −50 dB is near the
    background by design, docs/simulator.md)."""
    world = claytor_world(seed, **kw)  # type: ignore[arg-type]
    (noodle,) = world.targets
    return dataclasses.replace(world, targets=(dataclasses.replace(noodle, ts_db=-27.0),))


def _sim(world: World, **kw: object) -> PingSimulator:
    return PingSimulator(GEOMETRY, SonarAcoustics(), world, **kw)  # type: ignore[arg-type]


def _mean_intensity(sim: PingSimulator, pose: Pose, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    pings = [10 ** (sim.simulate_ping(pose, 0.0, rng).level_db / 10) for _ in range(n)]
    return np.mean(pings, axis=0)


def test_on_axis_sphere_echo_obeys_the_sonar_equation() -> None:
    water = Water(temperature_c=20.0, salinity_ppt=0.1)
    l_bin = GEOMETRY.bin_length_m
    k = 120
    radius = 0.1
    centre_range = k * l_bin + radius  # the echo's leading edge at a bin edge
    world = World(
        water, Seafloor(500.0), Surface(), targets=(Sphere((centre_range, 0, 50), radius),)
    )
    sim = _sim(world)
    pose = Pose((0.0, 0.0, 50.0))
    lv = sim.expected_levels(pose, 0.0)
    alpha = float(water.absorption_db_per_m(200e3, 50.0))
    want = 200.0 - 2 * float(transmission_loss_db(k * l_bin, alpha))
    want += float(sphere_target_strength_db(radius))
    c = GEOMETRY.beam_index("C")
    assert lv.echo_db[c, k] == pytest.approx(want, abs=0.1)
    assert np.all(lv.echo_db[c, :k] == -np.inf)
    # The matched pulse fills exactly one bin.
    assert lv.echo_db[c, k + 1] < want - 40.0


def test_target_near_a_beam_edge_leaks_in_through_the_pattern() -> None:
    az = math.radians(6.5)  # outside C's 5° half-width, inside H+1's footprint
    r = 20.0
    world = World(
        Water(),
        Seafloor(500.0),
        Surface(),
        targets=(Sphere((r * math.cos(az), r * math.sin(az), 50.0), 0.2),),
    )
    lv = _sim(world).expected_levels(Pose((0.0, 0.0, 50.0)), 0.0)
    c, h1 = GEOMETRY.beam_index("C"), GEOMETRY.beam_index("H+1")
    pat = _sim(world).patterns
    peak_c = float(np.max(lv.echo_db[c]))
    peak_h1 = float(np.max(lv.echo_db[h1]))
    b_c = float(piston_beam_pattern(pat.ka_az[c], az))
    b_h1 = float(piston_beam_pattern(pat.ka_az[h1], math.radians(15.0) - az))
    assert peak_c - peak_h1 == pytest.approx(20 * math.log10(b_c / b_h1), abs=0.05)
    assert peak_c < peak_h1
    assert peak_c > float(np.max(lv.background_db[c, 80:95])) + 10.0  # visible in C


def test_straight_approach_draws_a_diagonal_line_in_the_centre_beam() -> None:
    world = _bright_claytor(4, n_boats=0)
    sim = _sim(world)
    rng = np.random.default_rng(9)
    speed, dt = 1.5, 0.1
    times = np.arange(0.0, 18.0, dt)
    c = GEOMETRY.beam_index("C")
    peaks, truth = [], []
    for t in times:
        pose = Pose((-45.0 + speed * t, 0.0, DEPTH_M))
        ping = sim.simulate_ping(pose, float(t), rng)
        # Beyond 5 m: the near-range volume reverberation (a real sonar's blanked ring-down).
        beyond = GEOMETRY.bin_centres_m > 5.0
        peaks.append(GEOMETRY.bin_centres_m[beyond][int(np.argmax(ping.level_db[c, beyond]))])
        q = world.targets[0].closest_point(pose.position_ned_m, float(t))
        truth.append(float(np.linalg.norm(q - pose.position_ned_m)))
    peaks_a, truth_a = np.array(peaks), np.array(truth)
    # Theil-Sen: the few pings where the near-range volume reverberation outshines the echo
    # (bounded below) would swing a least-squares slope by 10 % or more, whatever the seed.
    slope = theilslopes(peaks_a, times).slope
    assert slope == pytest.approx(-speed, rel=0.03)
    near = np.abs(peaks_a - truth_a) <= 2 * GEOMETRY.bin_length_m
    assert near.mean() > 0.95
    step = np.median(np.diff(peaks_a))
    assert step == pytest.approx(-speed * dt, abs=GEOMETRY.bin_length_m)


def _onset_range(level: np.ndarray, min_range_m: float) -> float:
    """First range beyond ``min_range_m`` whose smoothed level is within 6 dB of the maximum."""
    r = GEOMETRY.bin_centres_m
    smooth = np.convolve(level, np.ones(5) / 5, mode="same")
    with np.errstate(divide="ignore"):
        db = 10 * np.log10(smooth)
    ok = r > min_range_m
    top = db[ok].max()
    first = np.flatnonzero(ok & (db >= top - 6.0))[0]
    return float(r[first])


def test_seafloor_and_surface_reverberation_start_where_the_beams_meet_them() -> None:
    world = World(Water(), Seafloor(DEPTH_M + ALTITUDE_M), Surface(3.0))
    sim = _sim(world)
    pose = Pose((0.0, 0.0, DEPTH_M))
    mean = _mean_intensity(sim, pose, 64, seed=2)
    # The lower edge of V-2 (-45°) meets the bottom at altitude / sin 45°; the nadir echo
    # (through the side lobes at 90°) comes first, at the altitude itself.
    v2 = GEOMETRY.beam_index("V-2")
    edge = ALTITUDE_M / math.sin(math.radians(45.0))
    assert _onset_range(mean[v2], 1.15 * ALTITUDE_M) == pytest.approx(edge, rel=0.1)
    # V-1's lower edge (-25°) meets it at 40 m: there its level has risen far above mid-range.
    v1 = GEOMETRY.beam_index("V-1")
    r = GEOMETRY.bin_centres_m
    edge1 = ALTITUDE_M / math.sin(math.radians(25.0))
    before = np.median(mean[v1][(r > 22) & (r < 28)])
    after = np.median(mean[v1][(r > edge1) & (r < edge1 + 5)])
    assert 10 * math.log10(after / before) > 6.0
    # The upper edge of V+2 (45°) meets the surface at depth / sin 45°.
    v2u = GEOMETRY.beam_index("V+2")
    edge_s = DEPTH_M / math.sin(math.radians(45.0))
    assert _onset_range(mean[v2u], 1.15 * DEPTH_M) == pytest.approx(edge_s, rel=0.1)
    # Exactly nothing from a boundary before the ray can reach it (expected levels).
    lv = sim.expected_levels(pose, 0.0)
    first_floor = r[np.argmax(np.isfinite(lv.seafloor_db).any(axis=0))]
    first_surf = r[np.argmax(np.isfinite(lv.surface_db).any(axis=0))]
    assert first_floor == pytest.approx(ALTITUDE_M, abs=GEOMETRY.bin_length_m)
    assert first_surf == pytest.approx(DEPTH_M, abs=GEOMETRY.bin_length_m)


def test_pitching_down_brings_the_bottom_closer_in_the_centre_beam() -> None:
    world = World(Water(), Seafloor(DEPTH_M + ALTITUDE_M), Surface(3.0))
    sim = _sim(world)
    c = GEOMETRY.beam_index("C")
    level = sim.expected_levels(Pose((0.0, 0.0, DEPTH_M), pitch_rad=math.radians(-30.0)), 0.0)
    assert _onset_range(10 ** (level.seafloor_db[c] / 10), 1.15 * ALTITUDE_M) == pytest.approx(
        ALTITUDE_M / math.sin(math.radians(35.0)), rel=0.1
    )


def test_boat_noise_raises_every_range_of_the_beams_facing_it() -> None:
    # Calm water (1 m/s wind): the surface reverberation V+1 hears far out stays below the
    # boat's noise (at 3 m/s Chapman & Harris give the far bins ~110 dB of reverberation).
    quiet = World(Water(), Seafloor(27.0), Surface(1.0))
    # A boat crossing ahead at the surface, 35 m away: elevation ≈ 15° (V+1's axis).
    boat = Boat(
        ((35.0, -100.0), (35.0, 100.0)), speed_mps=8.0, start_time_s=0.0, source_level_1khz_db=145.0
    )
    t = 100.0 / 8.0  # the boat is dead ahead
    loud = World(quiet.water, quiet.seafloor, quiet.surface, boats=(boat,))
    pose = Pose((0.0, 0.0, DEPTH_M))
    a = _mean_intensity(_sim(quiet), pose, 32, seed=3)
    rng = np.random.default_rng(3)
    sim_loud = _sim(loud)
    b = np.mean([10 ** (sim_loud.simulate_ping(pose, t, rng).level_db / 10) for _ in range(32)], 0)
    rise = 10 * np.log10(b / a)
    v1 = GEOMETRY.beam_index("V+1")
    r = GEOMETRY.bin_centres_m
    far = r > 25.0
    assert np.median(rise[v1, far]) > 10.0
    assert np.all(np.convolve(rise[v1], np.ones(9) / 9, "valid")[100:] > 3.0)
    # Facing away (down), V-2 sees the boat 50° off its axis, in the far side lobes.
    assert np.median(rise[GEOMETRY.beam_index("V-2"), far]) < 1.0
    # The side beams hear it through their first side lobe (-17.6 dB one-way), far less:
    # the boat's share of the expected noise, beam by beam.
    lv = sim_loud.expected_levels(pose, t)
    lv_quiet = _sim(quiet).expected_levels(pose, t)
    boat_db = 10 * np.log10(10 ** (lv.noise_db[:, 0] / 10) - 10 ** (lv_quiet.noise_db[:, 0] / 10))
    for name in ("H-2", "H+2"):
        assert boat_db[GEOMETRY.beam_index(name)] < boat_db[v1] - 8.0
    # Noise is not range-gated: flat across bins in the expected levels.
    assert np.ptp(lv.noise_db[v1]) == 0.0
    # The boat is silent before it starts.
    lv0 = sim_loud.expected_levels(pose, -1.0)
    assert lv0.noise_db[v1, 0] < lv.noise_db[v1, 0] - 20.0


def test_same_seed_same_ping_other_seed_other_fading() -> None:
    sim = _sim(claytor_world(1))
    pose = Pose((-20.0, 0.0, DEPTH_M))
    a = sim.simulate_ping(pose, 3.0, np.random.default_rng(5))
    b = sim.simulate_ping(pose, 3.0, np.random.default_rng(5))
    c = sim.simulate_ping(pose, 3.0, np.random.default_rng(6))
    assert isinstance(a, Ping)
    assert a.t_s == 3.0
    np.testing.assert_array_equal(a.level_db, b.level_db)
    assert np.mean(a.level_db != c.level_db) > 0.99


@pytest.mark.parametrize("model", ["rayleigh", "steady", "swerling1"])
def test_fading_preserves_the_mean_intensity(model: str) -> None:
    world = World(Water(), Seafloor(27.0), Surface(3.0), targets=(Sphere((20.0, 0, 10.0), 0.1),))
    sim = _sim(world)
    pose = Pose((0.0, 0.0, DEPTH_M))
    expected = 10 ** (sim.expected_levels(pose, 0.0).total_db / 10)
    rng = np.random.default_rng(8)
    n = 400
    draws = np.array(
        [sim.simulate_intensity(pose, 0.0, rng, target_fluctuation=model) for _ in range(n)]  # type: ignore[arg-type]
    )
    ratio = draws.mean(axis=0) / expected
    # Exponential intensity: the mean of n draws has relative s.d. 1/sqrt(n) = 5 %.
    assert np.median(np.abs(ratio - 1.0)) < 0.05
    assert np.mean(np.abs(ratio - 1.0) < 0.2) > 0.99


def test_steady_target_fluctuates_less_than_rayleigh() -> None:
    world = World(Water(), Seafloor(27.0), Surface(3.0), targets=(Sphere((20.0, 0, 10.0), 0.3),))
    sim = _sim(world)
    pose = Pose((0.0, 0.0, DEPTH_M))
    k = int(np.argmax(sim.expected_levels(pose, 0.0).echo_db[2]))
    rng = np.random.default_rng(1)
    steady = [
        sim.simulate_intensity(pose, 0.0, rng, target_fluctuation="steady")[2, k]
        for _ in range(200)
    ]
    ray = [sim.simulate_intensity(pose, 0.0, rng)[2, k] for _ in range(200)]
    assert np.std(steady) / np.mean(steady) < 0.2
    assert np.std(ray) / np.mean(ray) > 0.7


def test_background_is_the_expected_level_without_echoes_and_cache_is_exact() -> None:
    world = _bright_claytor(2)
    cached = _sim(world)
    uncached = _sim(world, cache_size=0)
    pose = Pose((-25.0, 3.0, DEPTH_M), roll_rad=0.02, pitch_rad=-0.05, yaw_rad=0.1)
    bg = cached.background_db(pose, 50.0)
    np.testing.assert_array_equal(bg, cached.background_db(pose, 50.0))  # from the cache
    np.testing.assert_array_equal(bg, uncached.background_db(pose, 50.0))
    lv = cached.expected_levels(pose, 50.0)
    np.testing.assert_allclose(lv.background_db, bg, rtol=1e-12)
    assert np.all(lv.total_db >= bg - 1e-9)
    assert np.any(lv.total_db > bg + 10.0)  # the float's echo
    assert np.all(cached.background_levels(pose, 50.0).echo_db == -np.inf)


def test_counts_round_trip_within_half_a_step() -> None:
    sim = _sim(claytor_world(3))
    pose = Pose((-30.0, 0.0, DEPTH_M))
    conv = CountsConverter(n_bits=12, db_per_count=0.05, reference_level_db=40.0)
    counts = sim.simulate_counts(pose, 1.0, np.random.default_rng(4), conv)
    ping = sim.simulate_ping(pose, 1.0, np.random.default_rng(4))
    assert counts.shape == (9, 219)
    assert counts.dtype == np.uint16
    back = conv.level_db_from_counts(counts, GEOMETRY.bin_centres_m)
    ok = (counts > 0) & (counts < conv.max_count)
    assert ok.mean() > 0.95
    np.testing.assert_array_less(np.abs(back - ping.level_db)[ok], 0.5 * conv.db_per_count + 1e-9)
    assert np.all(CountsConverter().counts_from_level_db(np.full((1, 2), 400.0), [1.0, 2.0]) == 255)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (
            lambda s: s.expected_levels((0.0, 0.0, 10.0), 0.0),
            "pose must be a fewbeam.simulate.Pose",
        ),
        (lambda s: s.expected_levels(Pose((0.0, 0.0, 10.0)), math.nan), "t_s must be finite"),
        (lambda s: s.expected_levels(Pose((0.0, 0.0, 10.0)), "0"), "t_s must be a real number"),
        (lambda s: s.expected_levels(Pose((0.0, 0.0, -1.0)), 0.0), "must be under water"),
        (lambda s: s.expected_levels(Pose((0.0, 0.0, 30.0)), 0.0), "not above the bottom"),
        (lambda s: s.simulate_ping(Pose((0.0, 0.0, 10.0)), 0.0, 1), "rng must be a numpy"),
        (
            lambda s: s.simulate_ping(
                Pose((0.0, 0.0, 10.0)), 0.0, np.random.default_rng(0), target_fluctuation="x"
            ),
            "target_fluctuation must be one of",
        ),
        (
            lambda s: s.simulate_counts(Pose((0.0, 0.0, 10.0)), 0.0, np.random.default_rng(0), 3),
            "converter must be a CountsConverter",
        ),
    ],
)
def test_simulator_errors(call: object, match: str) -> None:
    sim = _sim(claytor_world(0, n_boats=0))
    with pytest.raises(InputError, match=match):
        call(sim)  # type: ignore[operator]


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: PingSimulator(3, SonarAcoustics(), World()), "geometry must be a SonarGeometry"),  # type: ignore[arg-type]
        (lambda: PingSimulator(GEOMETRY, 3, World()), "acoustics must be a SonarAcoustics"),  # type: ignore[arg-type]
        (lambda: PingSimulator(GEOMETRY, SonarAcoustics(), 3), "world must be a World"),  # type: ignore[arg-type]
        (lambda: _sim(World(), cache_size=-1), "cache_size must be an integer >= 0"),
        (lambda: _sim(World(), n_phi=2), "n_phi must be an integer >= 4"),
        (lambda: _sim(World(), dx=0.0), "dx must be a positive number"),
        (lambda: SonarAcoustics(frequency_hz=-1.0), "frequency_hz must be > 0"),
        (lambda: SonarAcoustics(pulse_length_s=0.0), "pulse_length_s must be > 0"),
        (lambda: SonarAcoustics(source_level_db=math.nan), "source_level_db must be finite"),
        (lambda: Pose((0.0, 0.0)), "position_ned_m must be 3 finite numbers"),
        (lambda: Pose((0.0, 0.0, 1.0), roll_rad=math.inf), "roll_rad must be finite"),
        (lambda: CountsConverter(db_per_count=0.0), "db_per_count must be > 0"),
        (lambda: CountsConverter(n_bits=17), "n_bits must be an integer in 1..16"),
        (lambda: CountsConverter().counts_from_level_db([math.nan], [1.0]), "contains NaN"),
        (
            lambda: CountsConverter().level_db_from_counts([256], [1.0]),
            r"counts must be in 0\.\.255",
        ),
    ],
)
def test_construction_errors(make: object, match: str) -> None:
    with pytest.raises(InputError, match=match):
        make()  # type: ignore[operator]
