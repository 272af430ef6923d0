"""Water, bottom, boats and the field-trial world."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fewbeam.acoustics import absorption_francois_garrison1982, sound_speed_medwin1975
from fewbeam.errors import InputError
from fewbeam.world import (
    CLAYTOR_ANCHOR_NE_M,
    CLAYTOR_BOTTOM_DEPTH_M,
    CLAYTOR_FLOAT_TS_DB,
    Boat,
    Box,
    Cylinder,
    Seafloor,
    Sphere,
    Surface,
    TetheredFloat,
    Water,
    claytor_world,
)


def test_water_uses_the_acoustics_models_at_the_local_temperature() -> None:
    w = Water(temperature_profile=((0.0, 24.0), (10.0, 20.0), (20.0, 10.0)), salinity_ppt=0.1)
    assert float(w.temperature_at(15.0)) == pytest.approx(15.0)
    assert float(w.sound_speed_mps(15.0)) == pytest.approx(
        float(sound_speed_medwin1975(15.0, 0.1, 15.0))
    )
    assert float(w.absorption_db_per_m(200e3, 15.0)) == pytest.approx(
        float(absorption_francois_garrison1982(200e3, 15.0, 0.1, 15.0, 7.5)) / 1000.0
    )


def _slow_bilinear(gn: np.ndarray, ge: np.ndarray, gd: np.ndarray, n: float, e: float) -> float:
    n = min(max(n, gn[0]), gn[-1])
    e = min(max(e, ge[0]), ge[-1])
    i = min(int(np.searchsorted(gn, n, side="right") - 1), len(gn) - 2)
    j = min(int(np.searchsorted(ge, e, side="right") - 1), len(ge) - 2)
    tn = (n - gn[i]) / (gn[i + 1] - gn[i])
    te = (e - ge[j]) / (ge[j + 1] - ge[j])
    top = gd[i, j] * (1 - te) + gd[i, j + 1] * te
    bot = gd[i + 1, j] * (1 - te) + gd[i + 1, j + 1] * te
    return float(top * (1 - tn) + bot * tn)


def test_gridded_bathymetry_matches_a_slow_bilinear_oracle() -> None:
    rng = np.random.default_rng(0)
    gn = np.array([-50.0, -10.0, 0.0, 25.0, 60.0])
    ge = np.array([-40.0, 0.0, 40.0])
    gd = rng.uniform(10.0, 40.0, (5, 3))
    floor = Seafloor(20.0, grid_north_m=gn, grid_east_m=ge, grid_depth_m=gd)
    pts = rng.uniform(-80.0, 80.0, (50, 2))
    got = floor.depth_at(pts[:, 0], pts[:, 1])
    want = [_slow_bilinear(gn, ge, gd, n, e) for n, e in pts]
    np.testing.assert_allclose(got, want, rtol=1e-12)


def test_local_plane_is_exact_for_a_planar_bottom_and_its_grid() -> None:
    plane = Seafloor(20.0, slope_north=0.05, slope_east=-0.02)
    assert plane.local_plane(10.0, 5.0, 0.0, 50.0) == pytest.approx((20.4, 0.05, -0.02))
    gn = np.linspace(-100.0, 100.0, 11)
    ge = np.linspace(-100.0, 100.0, 9)
    nn, ee = np.meshgrid(gn, ge, indexing="ij")
    grid = Seafloor(
        20.0, grid_north_m=gn, grid_east_m=ge, grid_depth_m=20.0 + 0.05 * nn - 0.02 * ee
    )
    d0, sn, se = grid.local_plane(10.0, 5.0, 0.3, 50.0)
    assert (d0, sn, se) == pytest.approx((20.4, 0.05, -0.02), abs=1e-9)
    n = plane.normal_ned(0.05, -0.02)
    assert float(np.linalg.norm(n)) == pytest.approx(1.0)
    assert n[2] > 0.0


def test_boat_track_and_source_spectrum() -> None:
    b = Boat(((0.0, 0.0), (100.0, 0.0), (100.0, 100.0)), speed_mps=10.0, start_time_s=2.0)
    np.testing.assert_allclose(b.position_at(17.0), [100.0, 50.0, 0.5])
    assert b.end_time_s == pytest.approx(22.0)
    assert b.source_spectral_level_db(10e3) == pytest.approx(120.0)
    assert b.source_spectral_level_db(1e3) == pytest.approx(140.0)


def test_claytor_world_matches_the_field_trial() -> None:
    w = claytor_world(11)
    assert w.seafloor.depth_m == CLAYTOR_BOTTOM_DEPTH_M
    (noodle,) = w.targets
    assert isinstance(noodle, TetheredFloat)
    centre = noodle.centre_at(0.0)
    assert w.seafloor.depth_m - centre[2] == pytest.approx(15.0, abs=0.05)
    assert noodle.ts_db == CLAYTOR_FLOAT_TS_DB
    np.testing.assert_array_equal(noodle.anchor_ned[:2], CLAYTOR_ANCHOR_NE_M)
    assert 1 <= len(w.boats) <= 2
    for boat in w.boats:
        # Each track passes 20-80 m from the target.
        a, b = boat.waypoints_ne
        u = b - a
        d = abs(u[0] * (-a[1]) - u[1] * (-a[0])) / np.linalg.norm(u)
        assert 20.0 - 1e-9 <= d <= 80.0 + 1e-9
    assert 18.0 < float(w.water.temperature_at(10.0)) < 22.0
    assert w.water.salinity_ppt < 0.5
    same = claytor_world(np.random.default_rng(11))
    assert [b.start_time_s for b in same.boats] == [b.start_time_s for b in w.boats]
    other = claytor_world(12)
    assert other.targets[0].centre_at(5.0).tolist() != noodle.centre_at(5.0).tolist()
    assert len(claytor_world(1, n_boats=0).boats) == 0


def test_cylinder_target_strength_has_a_broadside_lobe() -> None:
    cyl = Cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 1.0, 0.05)
    broad = cyl.target_strength_db(np.array([1.0, 0.0, 0.0]), 200e3, 1500.0)
    lam = 1500.0 / 200e3
    assert broad == pytest.approx(10 * math.log10(0.05 * 1.0 / (2 * lam)), abs=1e-9)
    tilt = math.radians(2.0)
    off = cyl.target_strength_db(np.array([math.cos(tilt), 0.0, math.sin(tilt)]), 200e3, 1500.0)
    assert off < broad - 20.0
    low = Cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 1.0, 0.05, ts_broadside_db=-30.0)
    assert low.target_strength_db(np.array([1.0, 0.0, 0.0]), 200e3, 1500.0) == pytest.approx(-30.0)


def test_box_target_strength_peaks_at_normal_incidence() -> None:
    box = Box((0.0, 0.0, 0.0), (0.5, 0.5, 0.5))
    lam = 1500.0 / 200e3
    normal = box.target_strength_db(np.array([-1.0, 0.0, 0.0]), 200e3, 1500.0)
    spec = (1.0 / lam) ** 2 + 10 ** (-2.7)
    assert normal == pytest.approx(10 * math.log10(spec), abs=1e-6)
    d = np.array([-1.0, -1.0, 0.0]) / math.sqrt(2.0)
    oblique = box.target_strength_db(d, 200e3, 1500.0)
    assert oblique < normal - 30.0
    assert Sphere((0.0, 0.0, 0.0), 2.0).target_strength_db(d, 200e3, 1500.0) == pytest.approx(0.0)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Water(salinity_ppt=-1.0), "salinity_ppt must be >= 0"),
        (lambda: Water(ph=15.0), r"ph must be in \(0, 14\)"),
        (lambda: Water(temperature_profile=((5.0, 10.0), (2.0, 9.0))), "strictly increasing"),
        (lambda: Water(temperature_profile=((-1.0, 10.0),)), "depths must be >= 0"),
        (lambda: Water(temperature_profile=()), "must not be empty"),
        (lambda: Water(temperature_profile=((1.0,),)), "temperature_profile must be"),
        (lambda: Water(temperature_c=math.inf), "temperature_c must be finite"),
        (lambda: Surface(-1.0), "wind_speed_mps must be >= 0"),
        (lambda: Seafloor(0.0), "depth_m must be > 0"),
        (lambda: Seafloor(10.0, grid_north_m=[0.0, 1.0]), "needs grid_north_m, grid_east_m"),
        (
            lambda: Seafloor(
                10.0, grid_north_m=[0.0, 1.0], grid_east_m=[0.0, 1.0], grid_depth_m=[[1.0, 2.0]]
            ),
            r"grid_depth_m must have shape \(2, 2\)",
        ),
        (
            lambda: Seafloor(
                10.0, grid_north_m=[1.0, 0.0], grid_east_m=[0.0, 1.0], grid_depth_m=np.ones((2, 2))
            ),
            "strictly increasing",
        ),
        (
            lambda: Seafloor(
                10.0,
                grid_north_m=[0.0, 1.0],
                grid_east_m=[0.0, 1.0],
                grid_depth_m=-np.ones((2, 2)),
            ),
            "grid_depth_m must be finite and > 0",
        ),
        (lambda: Boat(((0.0, 0.0),)), r"shape \(k >= 2, 2\)"),
        (lambda: Boat(((0.0, 0.0), (0.0, 0.0))), "consecutive waypoints must differ"),
        (lambda: Boat(((0.0, 0.0), (1.0, 0.0)), speed_mps=0.0), "speed_mps must be > 0"),
        (lambda: Boat(((0.0, 0.0), (1.0, 0.0))).source_spectral_level_db(0.0), "frequency_hz"),
        (lambda: claytor_world("a"), "seed must be an int"),  # type: ignore[arg-type]
        (lambda: claytor_world(1, n_boats=-1), "n_boats must be an integer >= 0"),
        (lambda: claytor_world(1, duration_s=0.0), "duration_s must be > 0"),
    ],
)
def test_errors(make: object, match: str) -> None:
    with pytest.raises(InputError, match=match):
        make()  # type: ignore[operator]
