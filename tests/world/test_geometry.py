"""Truth geometry of the world: signed distances, closest points, hull clearance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam.errors import InputError
from fewbeam.world import Box, Cylinder, Seafloor, Sphere, Surface, TetheredFloat, Water, World

coords = st.floats(-20.0, 20.0, allow_nan=False)


def _world(*targets: object) -> World:
    return World(Water(), Seafloor(50.0), Surface(), targets=tuple(targets))  # type: ignore[arg-type]


def test_sphere_clearance_exact() -> None:
    w = _world(Sphere((20.0, 0.0, 10.0), 1.0))
    assert w.clearance_m((0.0, 0.0, 10.0), 0.25)[0] == pytest.approx(18.75, abs=1e-12)
    # A capsule pointing at the sphere: its nose is length/2 closer.
    c = w.clearance_m((0.0, 0.0, 10.0), 0.25, hull_length_m=2.0)[0]
    assert c == pytest.approx(17.75, abs=1e-6)
    # Broadside to the sphere: the capsule's closest point is its centre.
    c = w.clearance_m((0.0, 0.0, 10.0), 0.25, hull_length_m=2.0, heading_rad=math.pi / 2)[0]
    assert c == pytest.approx(18.75, abs=1e-6)


def test_cylinder_distances_exact() -> None:
    cyl = Cylinder((0.0, 0.0, 10.0), (0.0, 0.0, 1.0), 2.0, 0.5)
    pts = np.array(
        [
            [3.0, 0.0, 10.0],  # side: 3 - 0.5
            [0.0, 0.0, 14.0],  # below the end cap: 4 - 1
            [3.5, 0.0, 15.0],  # off the rim: hypot(3, 4)
            [0.2, 0.0, 10.0],  # inside: -(0.5 - 0.2)
        ]
    )
    np.testing.assert_allclose(cyl.signed_distance_m(pts), [2.5, 3.0, 5.0, -0.3], atol=1e-12)
    np.testing.assert_allclose(cyl.closest_point(pts[2]), [0.5, 0.0, 11.0], atol=1e-12)


def test_tilted_cylinder_matches_rotated_frame() -> None:
    axis = np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0)
    cyl = Cylinder((0.0, 0.0, 0.0), axis, 4.0, 1.0)
    # A point 3 m from the axis, perpendicular to it, mid-length.
    p = 3.0 * np.array([1.0, -1.0, 0.0]) / math.sqrt(2.0)
    assert float(cyl.signed_distance_m(p)) == pytest.approx(2.0)
    # A point on the axis beyond the end: 5 - 2.
    assert float(cyl.signed_distance_m(5.0 * axis)) == pytest.approx(3.0)


def test_box_distances_exact_and_yaw() -> None:
    box = Box((0.0, 0.0, 10.0), (2.0, 1.0, 0.5))
    np.testing.assert_allclose(
        box.signed_distance_m(np.array([[5.0, 0.0, 10.0], [0.0, 3.0, 10.0], [0.0, 0.0, 10.0]])),
        [3.0, 2.0, -0.5],
    )
    turned = Box((0.0, 0.0, 10.0), (2.0, 1.0, 0.5), yaw_rad=math.pi / 2)
    # Turned by 90°, its long side lies east-west.
    assert float(turned.signed_distance_m(np.array([0.0, 5.0, 10.0]))) == pytest.approx(3.0)
    assert float(turned.signed_distance_m(np.array([5.0, 0.0, 10.0]))) == pytest.approx(4.0)


def test_wall_and_clearance() -> None:
    wall = Box.wall((30.0, -10.0), (30.0, 10.0), top_depth_m=0.0, bottom_depth_m=20.0)
    w = _world(wall)
    assert w.clearance_m((0.0, 0.0, 10.0), 0.5)[0] == pytest.approx(30.0 - 0.1 - 0.5)
    assert not w.collided((29.0, 0.0, 10.0), 0.5)
    assert w.collided((29.5, 0.0, 10.0), 0.5)


def _slow_segment_min(target: object, start: np.ndarray, axis: np.ndarray, length: float) -> float:
    s = np.linspace(0.0, length, 20001)
    return float(np.min(target.signed_distance_m(start + s[:, None] * axis)))  # type: ignore[attr-defined]


@settings(max_examples=40, deadline=None)
@given(
    cx=coords,
    cy=coords,
    cz=coords,
    heading=st.floats(-math.pi, math.pi),
    pitch=st.floats(-1.0, 1.0),
    kind=st.sampled_from(["sphere", "cylinder", "box"]),
)
def test_capsule_clearance_matches_dense_sampling(
    cx: float, cy: float, cz: float, heading: float, pitch: float, kind: str
) -> None:
    target: Sphere | Cylinder | Box
    if kind == "sphere":
        target = Sphere((cx, cy, cz), 1.5)
    elif kind == "cylinder":
        target = Cylinder((cx, cy, cz), (0.3, -0.5, 1.0), 3.0, 0.4)
    else:
        target = Box((cx, cy, cz), (1.0, 2.0, 0.5), yaw_rad=0.7)
    w = _world(target)
    length = 1.6
    got = w.clearance_m(
        (0.0, 0.0, 0.0), 0.1, hull_length_m=length, heading_rad=heading, pitch_rad=pitch
    )[0]
    cp = math.cos(pitch)
    axis = np.array([cp * math.cos(heading), cp * math.sin(heading), -math.sin(pitch)])
    want = _slow_segment_min(target, -0.5 * length * axis, axis, length) - 0.1
    assert got == pytest.approx(want, abs=2e-4)


def test_closest_point_lies_on_surface_and_is_nearest() -> None:
    rng = np.random.default_rng(3)
    targets = [
        Sphere((1.0, 2.0, 3.0), 1.0),
        Cylinder((1.0, 2.0, 3.0), (1.0, 0.0, 1.0), 2.0, 0.5),
        Box((1.0, 2.0, 3.0), (1.0, 0.5, 2.0), yaw_rad=0.3),
    ]
    for target in targets:
        for _ in range(20):
            p = rng.uniform(-10, 10, 3)
            if float(target.signed_distance_m(p)) <= 0:
                continue
            q = target.closest_point(p)
            assert abs(float(target.signed_distance_m(q))) < 1e-9
            assert float(np.linalg.norm(p - q)) == pytest.approx(
                float(target.signed_distance_m(p)), abs=1e-9
            )


def test_tethered_float_stays_on_tether_and_moves() -> None:
    f = TetheredFloat.drifting((0.0, 0.0, 27.0), 15.0, np.random.default_rng(5))
    ts = np.linspace(0.0, 300.0, 61)
    centres = np.array([f.centre_at(t) for t in ts])
    np.testing.assert_allclose(np.linalg.norm(centres - f.anchor_ned, axis=1), 15.0)
    horiz = np.linalg.norm(centres[:, :2], axis=1)
    assert horiz.max() <= 0.4 + 1e-12
    assert horiz.max() > 0.05  # it drifts
    assert np.all(np.abs(centres[:, 2] - 12.0) < 0.01)
    np.testing.assert_allclose(np.linalg.norm(f.axis_at(10.0)), 1.0)
    same = TetheredFloat.drifting((0.0, 0.0, 27.0), 15.0, np.random.default_rng(5))
    np.testing.assert_array_equal(same.centre_at(42.0), f.centre_at(42.0))


def test_collided_with_seafloor_checks_the_hull_ends() -> None:
    w = _world()
    assert not w.collided((0.0, 0.0, 49.0), 0.5, include_seafloor=True)
    # Pitched 30° nose down with a 4 m hull: the nose reaches 1 m deeper.
    assert w.collided((0.0, 0.0, 49.0), 0.5, hull_length_m=4.0, pitch_rad=-math.pi / 6)
    assert not w.collided((0.0, 0.0, 49.6), 0.5, include_seafloor=False)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Sphere((0.0, 0.0), 1.0), r"centre_ned must have shape \(3,\)"),
        (lambda: Sphere((0.0, 0.0, 0.0), -1.0), "radius_m must be > 0"),
        (lambda: Cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0, 0.1), "non-zero vector"),
        (lambda: Box((0.0, 0.0, 0.0), (1.0, 0.0, 1.0)), "half_extents_m must all be > 0"),
        (
            lambda: Box.wall((0.0, 0.0), (0.0, 0.0), top_depth_m=0.0, bottom_depth_m=1.0),
            "must differ",
        ),
        (
            lambda: Box.wall((0.0, 0.0), (1.0, 0.0), top_depth_m=5.0, bottom_depth_m=1.0),
            "must be below top_depth_m",
        ),
        (
            lambda: TetheredFloat((0.0, 0.0, 0.0), 2.0, drift_north_m=(1.0,)),
            "same length",
        ),
        (
            lambda: TetheredFloat(
                (0.0, 0.0, 0.0),
                2.0,
                drift_north_m=(1.5,),
                drift_east_m=(0.0,),
                drift_period_s=(10.0,),
                drift_phase_rad=(0.0,),
            ),
            "half the tether",
        ),
        (
            lambda: TetheredFloat(
                (0.0, 0.0, 0.0),
                2.0,
                drift_north_m=(0.1,),
                drift_east_m=(0.0,),
                drift_period_s=(0.0,),
                drift_phase_rad=(0.0,),
            ),
            "drift_period_s must all be > 0",
        ),
        (
            lambda: TetheredFloat.drifting((0.0, 0.0, 0.0), 2.0, 3),  # type: ignore[arg-type]
            "rng must be a numpy.random.Generator",
        ),
        (lambda: Sphere((0.0, 0.0, 0.0), 1.0).signed_distance_m([1.0, 2.0]), r"\(\.\.\., 3\)"),
        (lambda: World(targets=(3,)), "targets must be a sequence"),  # type: ignore[arg-type]
        (lambda: World(boats=(3,)), "boats must be a sequence"),  # type: ignore[arg-type]
        (lambda: World(water=3), "water must be a Water"),  # type: ignore[arg-type]
        (lambda: World(shipping_activity=2.0), r"shipping_activity must be in \[0, 1\]"),
        (lambda: _world().clearance_m((0.0, 0.0, 0.0), -1.0), "hull_radius_m must be >= 0"),
        (
            lambda: _world().clearance_m((0.0, 0.0, 0.0), 1.0, hull_length_m=-1.0),
            "hull_length_m must be >= 0",
        ),
        (lambda: _world().clearance_m((0.0, 0.0, math.nan), 1.0), "position_ned must be finite"),
    ],
)
def test_errors(make: object, match: str) -> None:
    with pytest.raises(InputError, match=match):
        make()  # type: ignore[operator]
