"""SonarGeometry: the prototype layout, the other layouts, and every documented error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fewbeam import Beam, GeometryError, SonarGeometry


def test_paper_prototype_matches_design() -> None:
    g = SonarGeometry.paper_9beam()
    assert (g.n_beams, g.n_bins, g.max_range_m) == (9, 219, 50.0)
    assert g.beam_names == ("H-2", "H-1", "C", "H+1", "H+2", "V-2", "V-1", "V+1", "V+2")
    np.testing.assert_allclose(np.degrees(g.azimuth_edges_rad), [-45, -25, -5, 5, 25, 45])
    np.testing.assert_allclose(np.degrees(g.elevation_edges_rad), [-45, -25, -5, 5, 25, 45])
    assert g.bin_length_m == pytest.approx(50.0 / 219)
    widths = {b.name: math.degrees(b.azimuth_width_rad) for b in g.beams}
    assert widths["C"] == pytest.approx(10.0)
    assert widths["H+2"] == pytest.approx(20.0)
    centres = {b.name: math.degrees(b.azimuth_rad) for b in g.beams}
    assert centres["H+1"] == pytest.approx(15.0)
    assert centres["H-2"] == pytest.approx(-35.0)
    elev = {b.name: math.degrees(b.elevation_rad) for b in g.beams}
    assert elev["V+2"] == pytest.approx(35.0)
    assert g.n_cells_3d == 5 * 5 * 219


def test_beam_sectors_put_the_cross_in_the_centre_row_and_column() -> None:
    g = SonarGeometry.paper_9beam()
    sectors = {
        name: tuple(s) for name, s in zip(g.beam_names, g.beam_sectors.tolist(), strict=True)
    }
    assert sectors["H-2"] == (0, 2)
    assert sectors["C"] == (2, 2)
    assert sectors["H+2"] == (4, 2)
    assert sectors["V-2"] == (2, 0)
    assert sectors["V+2"] == (2, 4)


def test_range_bins() -> None:
    g = SonarGeometry.paper_9beam()
    assert g.range_edges_m.shape == (220,)
    assert g.range_edges_m[0] == 0.0
    assert g.range_edges_m[-1] == pytest.approx(50.0)
    assert g.bin_centres_m[0] == pytest.approx(g.bin_length_m / 2)
    assert not g.range_edges_m.flags.writeable


@pytest.mark.parametrize(
    ("geometry", "names", "n_az", "n_el"),
    [
        (SonarGeometry.single_beam(), ("C",), 1, 1),
        (SonarGeometry.horizontal_fan(3), ("H-1", "C", "H+1"), 3, 1),
        (SonarGeometry.horizontal_fan(5), ("H-2", "H-1", "C", "H+1", "H+2"), 5, 1),
        (SonarGeometry.cross(3), ("H-1", "C", "H+1", "V-1", "V+1"), 3, 3),
        (SonarGeometry.cross(7), None, 7, 7),
    ],
)
def test_other_layouts(
    geometry: SonarGeometry, names: tuple[str, ...] | None, n_az: int, n_el: int
) -> None:
    if names is not None:
        assert geometry.beam_names == names
    assert len(geometry.azimuth_edges_rad) - 1 == n_az
    assert len(geometry.elevation_edges_rad) - 1 == n_el


def test_single_fan_has_one_sector_as_wide_as_its_narrowest_beam() -> None:
    g = SonarGeometry.horizontal_fan(3)
    np.testing.assert_allclose(np.degrees(g.elevation_edges_rad), [-5.0, 5.0])


def test_uniform_fan_like_an_imaging_sonar() -> None:
    g = SonarGeometry.uniform_fan(128, span_deg=130.0, n_bins=512)
    assert (g.n_beams, g.n_bins) == (128, 512)
    assert g.beam_names[0] == "F000"
    assert g.beam_names[-1] == "F127"
    np.testing.assert_allclose(np.degrees(g.azimuth_edges_rad[[0, -1]]), [-65.0, 65.0])
    np.testing.assert_allclose(np.diff(g.azimuth_edges_rad), math.radians(130.0 / 128))
    np.testing.assert_allclose(np.degrees(g.elevation_edges_rad), [-10.0, 10.0])
    assert g.beam_sectors[:, 0].tolist() == list(range(128))


def test_unit_vectors_follow_the_conventions() -> None:
    g = SonarGeometry.paper_9beam()
    u = g.beam_unit_vectors_body
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0)
    starboard = u[g.beam_index("H+2")]
    up = u[g.beam_index("V+2")]
    assert starboard[1] > 0  # starboard is +y
    assert up[2] < 0  # up is -z
    np.testing.assert_allclose(u[g.beam_index("C")], [1.0, 0.0, 0.0])


def test_with_bins_keeps_the_beams() -> None:
    g = SonarGeometry.paper_9beam().with_bins(876)
    assert g.n_bins == 876
    assert g.beam_names == SonarGeometry.paper_9beam().beam_names


def _beam(name: str, az_deg: float, width_deg: float) -> Beam:
    w = math.radians(width_deg)
    return Beam(name, math.radians(az_deg), 0.0, w, w, ("H",))


def test_overlapping_sectors_are_rejected_naming_the_beams() -> None:
    with pytest.raises(GeometryError, match=r"beams 'A' and 'B' overlap by 2 deg"):
        SonarGeometry((_beam("A", 0, 10), _beam("B", 8, 10)), 10, 10.0)


def test_gapped_sectors_are_rejected_naming_the_beams() -> None:
    with pytest.raises(GeometryError, match=r"beams 'A' and 'B' leave a gap of 3 deg"):
        SonarGeometry((_beam("A", 0, 10), _beam("B", 11, 6)), 10, 10.0)


@pytest.mark.parametrize("width", [0.0, -1.0])
def test_non_positive_width_is_rejected_naming_the_beam(width: float) -> None:
    with pytest.raises(GeometryError, match=r"beam 'X': azimuth_width_rad must be positive"):
        SonarGeometry((Beam("X", 0.0, 0.0, width, 0.1, ("H",)),), 10, 10.0)


def test_non_finite_angle_is_rejected() -> None:
    with pytest.raises(GeometryError, match=r"beam 'X': azimuth_rad must be a finite number"):
        SonarGeometry((Beam("X", math.nan, 0.0, 0.1, 0.1, ("H",)),), 10, 10.0)


@pytest.mark.parametrize("n_bins", [0, -3])
def test_zero_bins_rejected(n_bins: int) -> None:
    with pytest.raises(GeometryError, match="n_bins must be at least 1"):
        SonarGeometry.paper_9beam().with_bins(n_bins)


def test_non_integer_bins_rejected() -> None:
    with pytest.raises(GeometryError, match="n_bins must be an integer"):
        SonarGeometry((_beam("A", 0, 10),), 2.5, 10.0)  # type: ignore[arg-type]


def test_bad_range_rejected() -> None:
    with pytest.raises(GeometryError, match="max_range_m must be a positive finite number"):
        SonarGeometry((_beam("A", 0, 10),), 10, -1.0)


def test_duplicate_names_rejected() -> None:
    with pytest.raises(GeometryError, match="repeated: A"):
        SonarGeometry((_beam("A", 0, 10), _beam("A", 10, 10)), 10, 10.0)


def test_empty_layout_rejected() -> None:
    with pytest.raises(GeometryError, match="at least one beam"):
        SonarGeometry((), 10, 10.0)


def test_bad_fan_rejected() -> None:
    with pytest.raises(GeometryError, match="fans must be"):
        SonarGeometry((Beam("A", 0.0, 0.0, 0.1, 0.1, ("X",)),), 10, 10.0)  # type: ignore[arg-type]


def test_horizontal_beam_must_be_at_zero_elevation() -> None:
    with pytest.raises(GeometryError, match="horizontal fan must point at zero elevation"):
        SonarGeometry((Beam("A", 0.0, 0.2, 0.1, 0.1, ("H",)),), 10, 10.0)


def test_vertical_beam_must_be_at_zero_azimuth() -> None:
    with pytest.raises(GeometryError, match="vertical fan must point at zero azimuth"):
        SonarGeometry((Beam("A", 0.2, 0.0, 0.1, 0.1, ("V",)),), 10, 10.0)


def test_two_fans_need_one_shared_centre_beam() -> None:
    w = math.radians(10)
    beams = (Beam("H", 0.0, 0.0, w, w, ("H",)), Beam("V", 0.0, 0.0, w, w, ("V",)))
    with pytest.raises(GeometryError, match="exactly one centre beam"):
        SonarGeometry(beams, 10, 10.0)


def test_fan_beyond_ninety_degrees_rejected() -> None:
    with pytest.raises(GeometryError, match=r"within \+-90 deg"):
        SonarGeometry.uniform_fan(4, span_deg=200.0)


def test_even_cross_rejected() -> None:
    with pytest.raises(GeometryError, match="odd number"):
        SonarGeometry.cross(4)


def test_unknown_beam_name() -> None:
    with pytest.raises(GeometryError, match="no beam named 'Q'"):
        SonarGeometry.paper_9beam().beam_index("Q")
