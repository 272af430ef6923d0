"""Cross-beam fading: one scatterer seen by overlapping beams fades in all of them at once.

The references are slow, obviously correct integrals written here: each beam as the
circular piston of its width (``piston_beam_pattern`` at the angle from its axis), summed on
a latitude-longitude grid. The intensity correlation of two jointly circular Gaussian
amplitudes is the squared magnitude of their complex correlation, ``|ρ|²``; the Monte Carlo
estimates pool many bins of many seeded pings, each intensity divided by its expected value.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fewbeam.acoustics import piston_beam_pattern, piston_ka_from_beamwidth
from fewbeam.errors import ConfigError, InputError
from fewbeam.scenario._config_build import build_run_setup
from fewbeam.scenario._config_load import load_scenario
from fewbeam.simulate import PingSimulator, Pose, SonarAcoustics
from fewbeam.simulate._fading import background_factor
from fewbeam.sonar import SonarGeometry
from fewbeam.world import Boat, Seafloor, Sphere, Surface, Water, World

GEOMETRY = SonarGeometry.paper_9beam()
DEEP_M = 500.0  # far from the surface and the bottom: nothing but the water column in range


def _sim(world: World, fading: str = "correlated") -> PingSimulator:
    return PingSimulator(GEOMETRY, SonarAcoustics(), world, cross_beam_fading=fading)  # type: ignore[arg-type]


def _draws(sim: PingSimulator, pose: Pose, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.array([sim.simulate_intensity(pose, 0.0, rng) for _ in range(n)])


def _pooled_correlation(x: np.ndarray, y: np.ndarray) -> float:
    return float(np.corrcoef(x.reshape(-1), y.reshape(-1))[0, 1])


# ---------------------------------------------------------------- slow reference patterns
def _beam_pattern(name: str, directions: np.ndarray) -> np.ndarray:
    """One-way intensity pattern of a prototype beam: a circular piston around its axis."""
    beam = GEOMETRY.beams[GEOMETRY.beam_index(name)]
    assert beam.azimuth_width_rad == beam.elevation_width_rad
    az, el = beam.azimuth_rad, beam.elevation_rad
    axis = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), -math.sin(el)])
    ka = float(piston_ka_from_beamwidth(beam.azimuth_width_rad, GEOMETRY.contour_db, True))
    angle = np.arccos(np.clip(directions @ axis, -1.0, 1.0))
    return np.asarray(piston_beam_pattern(ka, angle), dtype=np.float64)


def _directions(az: np.ndarray, el: np.ndarray) -> np.ndarray:
    """Body-frame unit vectors (x forward, y starboard, z down; elevation positive up)."""
    a, e = np.meshgrid(az, el, indexing="ij")
    return np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), -np.sin(e)], -1).reshape(-1, 3)


def _overlap(b: np.ndarray, c: np.ndarray, weight: np.ndarray) -> float:
    norm = math.sqrt(np.sum(weight * b * b) * np.sum(weight * c * c))
    return float(np.sum(weight * b * c) / norm)


def _volume_rho(pair: tuple[str, str]) -> float:
    """∫ b_b b_c dΩ / sqrt(∫ b_b² dΩ ∫ b_c² dΩ) over the sphere, on a 0.2° grid."""
    step = math.radians(0.2)
    az = np.arange(-math.pi, math.pi, step) + 0.5 * step
    el = np.arange(-0.5 * math.pi, 0.5 * math.pi, step) + 0.5 * step
    d = _directions(az, el)
    weight = np.repeat(np.cos(el)[None, :], az.size, axis=0).reshape(-1)
    return _overlap(_beam_pattern(pair[0], d), _beam_pattern(pair[1], d), weight)


def _bottom_rho(pair: tuple[str, str], k: int, altitude_m: float, pulse_m: float) -> float:
    """ρ of the flat bottom's return in bin k for a level sonar, with every physical weight.

    A scatterer at depression ψ is at range r = h / sin ψ; its echo [r, r + L_p] overlaps bin
    k = [k l, (k + 1) l] for a length w(r); the footprint per solid angle is r² / sin ψ, Lambert
    scattering sin² ψ and spherical spreading r⁻⁴.
    """
    lb = GEOMETRY.bin_length_m
    r_lo, r_hi = max(k * lb - pulse_m, altitude_m), (k + 1) * lb
    dep = np.linspace(math.asin(altitude_m / r_hi), math.asin(altitude_m / r_lo), 101)
    dep = 0.5 * (dep[1:] + dep[:-1])
    step = math.radians(0.1)
    az = np.arange(-2.1, 2.1, step) + 0.5 * step  # ±120°: beyond, behind both beams' baffles
    d = _directions(az, -dep)
    psi = np.repeat(dep[None, :], az.size, axis=0).reshape(-1)
    r = altitude_m / np.sin(psi)
    w = np.clip(np.minimum(r + pulse_m, (k + 1) * lb) - np.maximum(r, k * lb), 0.0, None)
    weight = w * np.cos(psi) * np.sin(psi) / r**2  # dΩ ∝ cos ψ; r² / sin ψ · sin² ψ · r⁻⁴
    return _overlap(_beam_pattern(pair[0], d), _beam_pattern(pair[1], d), weight)


# --------------------------------------------------------------------------- the echoes
def _point_target_world() -> World:
    az = math.radians(7.0)  # between C (0°) and H+1 (15°): loud in both
    centre = (20.0 * math.cos(az), 20.0 * math.sin(az), DEEP_M)
    return World(Water(), Seafloor(2 * DEEP_M), Surface(), targets=(Sphere(centre, 0.3),))


@pytest.mark.parametrize("fading", ["correlated", "independent"])
def test_a_point_target_fades_together_in_overlapping_beams(fading: str) -> None:
    sim = _sim(_point_target_world(), fading)
    pose = Pose((0.0, 0.0, DEEP_M))
    lv = sim.expected_levels(pose, 0.0)
    c, h1 = GEOMETRY.beam_index("C"), GEOMETRY.beam_index("H+1")
    k = int(np.argmax(lv.echo_db[c]))
    # The echo is more than 40 dB above everything else in both beams.
    assert np.all(lv.echo_db[[c, h1], k] > lv.background_db[[c, h1], k] + 40.0)
    n = 400
    draws = _draws(sim, pose, n, seed=11)
    r = _pooled_correlation(draws[:, c, k], draws[:, h1, k])
    if fading == "correlated":
        # Exact value E_C E_H / (T_C T_H) > 0.9999; the sample correlation of two intensities
        # that are one exponential times a constant up to that residue is within 1e-3 of it.
        assert r > 0.999
    else:
        # Independent exponentials: the sample correlation has s.d. 1 / sqrt(n) = 0.05.
        assert abs(r) < 4.0 / math.sqrt(n)


def test_swerling1_target_is_one_amplitude_for_the_whole_ping() -> None:
    sim = _sim(_point_target_world())
    pose = Pose((0.0, 0.0, DEEP_M))
    lv = sim.expected_levels(pose, 0.0)
    beams = [GEOMETRY.beam_index("C"), GEOMETRY.beam_index("H+1")]
    echo, bg = 10 ** (lv.echo_db[beams] / 10), 10 ** (lv.background_db[beams] / 10)
    bins = np.flatnonzero(np.all(echo > 1e3 * bg, axis=0))  # the echo's bins, 30 dB clear
    assert bins.size == 2
    q = float(np.max(bg[:, bins] / echo[:, bins]))
    rng = np.random.default_rng(2)
    draws = np.array(
        [sim.simulate_intensity(pose, 0.0, rng, target_fluctuation="swerling1") for _ in range(64)]
    )
    gain = draws[:, beams][:, :, bins] / echo[:, bins]
    # One amplitude a per ping for both beams and bins: each gain is |a + w|², w ~ CN(0, q)
    # the background, |w| < 4.3 sqrt(q) but with probability 1e-8, so two gains differ by
    # less than 8.6 sqrt(q) (2 sqrt(g) + 17.2 sqrt(q)).
    g = gain[:, :1, :1]
    assert np.all(np.abs(gain - g) < 17.2 * np.sqrt(g * q) + 148.0 * q)
    assert np.std(g) > 0.5  # and a varies from ping to ping


# ----------------------------------------------------------------------- reverberation
@pytest.mark.parametrize("pair", [("C", "H+1"), ("H+1", "H+2"), ("C", "V+1")])
def test_volume_reverberation_correlation_is_the_patterns_overlap_squared(
    pair: tuple[str, str],
) -> None:
    world = World(Water(volume_scattering_db=-60.0), Seafloor(2 * DEEP_M), Surface())
    sim = _sim(world)
    pose = Pose((0.0, 0.0, DEEP_M))
    lv = sim.expected_levels(pose, 0.0)
    b, c = (GEOMETRY.beam_index(x) for x in pair)
    ks = np.arange(20, 219)
    total = 10 ** (lv.total_db / 10)
    vol = 10 ** (lv.volume_db / 10)
    rho = _volume_rho(pair)
    # The noise (>= 17 dB below) dilutes ρ to ρ sqrt(V_b V_c / (T_b T_c)).
    expected = float(np.mean(rho**2 * vol[b, ks] * vol[c, ks] / (total[b, ks] * total[c, ks])))
    n = 300
    draws = _draws(sim, pose, n, seed=5) / total
    r = _pooled_correlation(draws[:, b, ks], draws[:, c, ks])
    # n × 199 independent pairs of unit exponentials: the sample correlation has s.d. about
    # 1 / sqrt(59 700) = 0.004; allow 5 of them.
    assert r == pytest.approx(expected, abs=5.0 / math.sqrt(n * ks.size))
    assert expected > 0.04  # the pairs overlap: a test that independent fading fails


@pytest.mark.parametrize(("first", "last"), [(95, 125), (185, 215)])
def test_bottom_reverberation_of_stacked_beams_is_correlated_like_its_ring(
    first: int, last: int
) -> None:
    # V-2 and V-1 see the bottom through the same ring of directions in every range bin.
    # Calm water (1 m/s wind), so that the surface heard in their side lobes stays below the
    # bottom in these bins.
    world = World(Water(volume_scattering_db=-120.0), Seafloor(27.0), Surface(1.0))
    sim = _sim(world)
    pose = Pose((0.0, 0.0, 10.0))
    lv = sim.expected_levels(pose, 0.0)
    pair = ("V-2", "V-1")
    b, c = (GEOMETRY.beam_index(x) for x in pair)
    ks = np.arange(first, last)
    total = 10 ** (lv.total_db / 10)
    floor = 10 ** (lv.seafloor_db / 10)
    # The bottom dominates (the rest, diluting the correlation, is in ``expected``).
    assert np.all(floor[[b, c]][:, ks] > 10 * (total[[b, c]][:, ks] - floor[[b, c]][:, ks]))
    pulse_m = 0.5 * sim.sound_speed_mps(pose) * sim.pulse_length_s(pose)
    rho = np.array([_bottom_rho(pair, int(k), 17.0, pulse_m) for k in ks])
    dilution = floor[b, ks] * floor[c, ks] / (total[b, ks] * total[c, ks])
    expected = float(np.mean(rho**2 * dilution))
    n = 800
    draws = _draws(sim, pose, n, seed=7) / total
    r = _pooled_correlation(draws[:, b, ks], draws[:, c, ks])
    # Sampling s.d. at most 1 / sqrt(n × 30) = 0.0065 (4 s.d.: 0.026); the simulator reads
    # ρ from one-bin windows of 1° rings rather than the trapezoid of echo and bin, within
    # 0.05 of the reference where ρ changes fastest: allow 0.04 in |ρ|² in all.
    assert r == pytest.approx(expected, abs=0.04)
    assert r > 0.2


def test_noise_only_beams_are_uncorrelated() -> None:
    # No targets, no boundary in range and a source too weak for any reverberation to matter.
    world = World(Water(volume_scattering_db=-120.0), Seafloor(2 * DEEP_M), Surface())
    sim = PingSimulator(GEOMETRY, SonarAcoustics(source_level_db=100.0), world)
    pose = Pose((0.0, 0.0, DEEP_M))
    lv = sim.expected_levels(pose, 0.0)
    assert np.all(lv.noise_db > lv.volume_db + 30.0)
    total = 10 ** (lv.total_db / 10)
    n = 100
    draws = _draws(sim, pose, n, seed=3) / total
    corr = np.corrcoef(draws.transpose(1, 0, 2).reshape(GEOMETRY.n_beams, -1))
    off = corr[~np.eye(GEOMETRY.n_beams, dtype=bool)]
    # n × 219 pairs per beam pair: s.d. 1 / sqrt(21 900) = 0.0068; 36 pairs, allow 4.5 s.d.
    assert np.max(np.abs(off)) < 4.5 / math.sqrt(n * GEOMETRY.n_bins)


def test_independent_fading_keeps_the_beams_apart() -> None:
    world = World(Water(volume_scattering_db=-60.0), Seafloor(2 * DEEP_M), Surface())
    sim = _sim(world, "independent")
    pose = Pose((0.0, 0.0, DEEP_M))
    total = 10 ** (sim.expected_levels(pose, 0.0).total_db / 10)
    n = 200
    draws = _draws(sim, pose, n, seed=4) / total
    c, h1 = GEOMETRY.beam_index("C"), GEOMETRY.beam_index("H+1")
    assert abs(_pooled_correlation(draws[:, c], draws[:, h1])) < 4.0 / math.sqrt(n * 219)
    # Each sample is exponential: variance = mean² (relative s.d. of the variance ~ 2 %).
    assert np.var(draws) == pytest.approx(1.0, rel=0.1)


# ------------------------------------------------------------------------------- means
@pytest.mark.parametrize("fading", ["correlated", "independent"])
@pytest.mark.parametrize("model", ["rayleigh", "steady", "swerling1"])
def test_means_are_the_expected_levels(fading: str, model: str) -> None:
    boat = Boat(((30.0, -100.0), (30.0, 100.0)), speed_mps=8.0, start_time_s=0.0)
    world = World(
        Water(),
        Seafloor(27.0),
        Surface(3.0),
        targets=(Sphere((20.0, 0.0, 10.0), 0.1), Sphere((25.0, 6.0, 8.0), 0.2)),
        boats=(boat,),
    )
    sim = _sim(world, fading)
    pose = Pose((0.0, 0.0, 10.0))
    t = 12.5
    expected = 10 ** (sim.expected_levels(pose, t).total_db / 10)
    rng = np.random.default_rng(8)
    n = 400
    draws = np.array(
        [sim.simulate_intensity(pose, t, rng, target_fluctuation=model) for _ in range(n)]  # type: ignore[arg-type]
    )
    ratio = draws.mean(axis=0) / expected
    # Exponential intensity: the mean of n draws has relative s.d. 1/sqrt(n) = 5 %.
    assert np.median(np.abs(ratio - 1.0)) < 0.05
    assert np.mean(np.abs(ratio - 1.0) < 0.2) > 0.99


# ------------------------------------------------------------------- reproducibility
def test_same_seed_same_ping_with_or_without_the_cache() -> None:
    world = World(Water(), Seafloor(27.0), Surface(3.0), targets=(Sphere((20.0, 0, 10.0), 0.1),))
    pose = Pose((0.0, 0.0, 10.0), pitch_rad=-0.03, roll_rad=0.02)
    cached = _sim(world)
    uncached = PingSimulator(GEOMETRY, SonarAcoustics(), world, cache_size=0)
    a = cached.simulate_ping(pose, 0.0, np.random.default_rng(1)).level_db
    b = cached.simulate_ping(pose, 0.0, np.random.default_rng(1)).level_db
    c = uncached.simulate_ping(pose, 0.0, np.random.default_rng(1)).level_db
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)


def test_an_indefinite_covariance_from_round_off_still_factors() -> None:
    # Two beams "correlated" by 1.2: impossible, as round-off could make a near-1 pair.
    gram = np.array([[1.0, 1.2], [1.2, 1.0]])
    grams = np.broadcast_to(gram, (1, 3, 2, 2)).copy()
    power = np.full((1, 2, 3), 100.0)
    factor = background_factor(power, grams, np.full(2, 1e-3))
    cov = 2.0 * np.swapaxes(factor, -1, -2) @ factor
    np.testing.assert_allclose(np.diagonal(cov, axis1=1, axis2=2), 100.0 + 1e-3)
    assert np.all(np.linalg.eigvalsh(cov) > 0.0)
    np.testing.assert_allclose(cov[:, 0, 1], 100.0 + 1e-3, rtol=1e-6)  # clipped to ρ = 1


# -------------------------------------------------------------------------- interfaces
def test_bad_fading_name_is_refused() -> None:
    with pytest.raises(InputError, match="cross_beam_fading must be one of correlated"):
        PingSimulator(GEOMETRY, SonarAcoustics(), World(), cross_beam_fading="sometimes")  # type: ignore[arg-type]


SCENARIO = """
[scenario]
name = "t"
duration_s = 10.0

[vehicle]
model = "kinematic"

[sonar]
layout = "paper_9beam"
{extra}

[mission]
kind = "waypoints"
waypoints_ned_m = [[50.0, 0.0, 10.0]]
"""


def test_scenario_key_selects_the_model(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.format(extra=""), encoding="utf-8")
    assert build_run_setup(load_scenario(path)).cross_beam_fading == "correlated"
    path.write_text(SCENARIO.format(extra='cross_beam_fading = "independent"'), encoding="utf-8")
    assert build_run_setup(load_scenario(path)).cross_beam_fading == "independent"


def test_the_runner_simulates_with_the_scenario_model(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import fewbeam.scenario._runner as runner

    seen: list[str] = []

    class Spy(PingSimulator):
        def __init__(self, *args: object, **kwargs: object) -> None:
            seen.append(str(kwargs.get("cross_beam_fading")))
            super().__init__(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(runner, "PingSimulator", Spy)
    path = tmp_path / "s.toml"
    text = SCENARIO.format(extra='cross_beam_fading = "independent"')
    path.write_text(text.replace("duration_s = 10.0", "duration_s = 0.2"), encoding="utf-8")
    record = runner.run_closed_loop(build_run_setup(load_scenario(path)))
    assert seen == ["independent"]
    assert record.level_db.shape[1:] == (GEOMETRY.n_beams, GEOMETRY.n_bins)


def test_scenario_key_is_validated(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.format(extra='cross_beam_fading = "sometimes"'), encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    (line,) = str(info.value).splitlines()
    assert line.startswith(f"{path}: sonar.cross_beam_fading: ")
    assert "'correlated'" in line
