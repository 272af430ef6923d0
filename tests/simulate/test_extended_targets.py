"""Extended targets (walls, boxes, pilings) are heard part by part, each at its own range."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fewbeam.simulate import PingSimulator, Pose, SonarAcoustics
from fewbeam.sonar import SonarGeometry
from fewbeam.world import Box, Cylinder, Seafloor, Sphere, World

G = SonarGeometry.paper_9beam()
ACOUSTICS = SonarAcoustics()


def _levels(targets: list[object], pose: Pose) -> np.ndarray:
    world = World(targets=tuple(targets), seafloor=Seafloor(60.0))  # type: ignore[arg-type]
    sim = PingSimulator(G, ACOUSTICS, world)
    return sim.expected_levels(pose, 0.0).echo_db


POSE = Pose(np.array([0.0, 0.0, 20.0]), 0.0, 0.0, 0.0)


def test_a_wall_across_the_track_is_heard_in_every_beam_at_its_own_range() -> None:
    """A wall 20 m ahead, 80 m wide and 30 m high: each horizontal beam hears it where the
    beam's axis meets it, 20 / cos(azimuth) away (the closest-point model heard it in the
    centre beam only)."""
    wall = Box.wall((20.0, -40.0), (20.0, 40.0), top_depth_m=5.0, bottom_depth_m=35.0)
    echo = _levels([wall], POSE)
    for name in ("H-2", "H-1", "C", "H+1", "H+2"):
        b = G.beam_index(name)
        az = G.beams[b].azimuth_rad
        peak_m = float(G.bin_centres_m[int(np.nanargmax(echo[b]))])
        if name == "C":
            assert peak_m == pytest.approx(20.0, abs=0.5)
        else:
            # The beam's strongest part: between the normal's foot and its axis' range.
            assert 20.0 - 0.5 <= peak_m <= 20.0 / math.cos(az) + 1.5, (name, peak_m)
        # Heard well beyond the closest range (the parts off the normal).
        far = G.bin_centres_m > 20.0 / math.cos(abs(az)) + 0.5 if name != "C" else None
        if far is not None:
            assert np.nanmax(echo[b, far]) > np.nanmax(echo[b]) - 40.0


def _total_db(echo_row: np.ndarray) -> float:
    return float(10 * np.log10(np.nansum(10 ** (echo_row[np.isfinite(echo_row)] / 10))))


def test_a_large_plate_at_normal_incidence_returns_the_mirror_image() -> None:
    """``σ = R²/4``: the source's wave reflected from an image at twice the distance, not
    the far-field plate's ``(A/λ)²`` (80 dB more for this plate)."""
    r = 15.0
    plate = Box((r + 0.05, 0.0, 20.0), (0.05, 30.0, 30.0), diffuse_mu_db=-60.0)
    mirror = Sphere((r + 1.0, 0.0, 20.0), 1.0, ts_db=10 * math.log10(r**2 / 4))
    c = G.beam_index("C")
    got = _total_db(_levels([plate], POSE)[c])
    assert got == pytest.approx(_total_db(_levels([mirror], POSE)[c]), abs=0.5)
    far = plate.target_strength_db(np.array([1.0, 0.0, 0.0]), ACOUSTICS.frequency_hz, 1482.0)
    assert far > 10 * math.log10(r**2 / 4) + 60.0


def test_a_piling_is_heard_above_and_below_the_vehicle() -> None:
    """A vertical cylinder through the column: the vertical beams hear its diffuse side at
    the ranges where they meet it, so a climb or a dive does not look clear."""
    piling = Cylinder((15.0, 0.0, 25.0), (0.0, 0.0, 1.0), 50.0, 0.3)
    echo = _levels([piling], POSE)
    for name in ("V-1", "V+1"):
        b = G.beam_index(name)
        el = G.beams[b].elevation_rad
        at = int(np.searchsorted(G.range_edges_m, 14.7 / math.cos(el)) - 1)
        window = echo[b, max(at - 3, 0) : at + 4]
        assert np.isfinite(window).any()
        assert np.nanmax(window) > 100.0, name  # dB re 1 µPa, far above the noise floor


def test_compact_and_extended_agree_for_a_small_box_far_away() -> None:
    """A 0.1 m cube at 40 m: its scatterers add up to the far-field target strength."""
    cube = Box((40.0, 0.0, 20.0), (0.05, 0.05, 0.05))
    fixed = Box((40.0, 0.0, 20.0), (0.05, 0.05, 0.05), ts_db=cube.target_strength_db(
        np.array([1.0, 0.0, 0.0]), ACOUSTICS.frequency_hz, 1482.0))  # fmt: skip
    a, b = _levels([cube], POSE), _levels([fixed], POSE)
    c = G.beam_index("C")
    assert _total_db(a[c]) == pytest.approx(_total_db(b[c]), abs=0.5)


def test_scatterers_are_bounded_and_grouped() -> None:
    wall = Box.wall((20.0, -30.0), (20.0, 30.0), top_depth_m=0.0, bottom_depth_m=30.0)
    s = wall.scatterers(np.array([0.0, 0.0, 10.0]), 200e3, 1482.0, 50.0)
    assert s is not None
    assert np.all(s.sigma_m2 >= 0.0)
    assert s.points_ned.shape == (s.sigma_m2.size, 3)
    assert s.sigma_m2.size <= 2 * 600 + 6  # patches of at most two faces, specular points
    assert 10 < s.n_groups < 200
    # A fixed target strength keeps the compact model; so does a cylinder seen end-on.
    assert (
        Box((20.0, 0.0, 10.0), (1.0, 1.0, 1.0), ts_db=-10.0).scatterers(
            np.zeros(3), 200e3, 1482.0, 50.0
        )
        is None
    )
    cyl = Cylinder((20.0, 0.0, 10.0), (1.0, 0.0, 0.0), 4.0, 0.2)
    assert cyl.scatterers(np.array([0.0, 0.0, 10.0]), 200e3, 1482.0, 50.0) is None


def test_spheres_keep_the_point_model() -> None:
    assert not hasattr(Sphere((10.0, 0.0, 20.0), 0.5), "scatterers")
