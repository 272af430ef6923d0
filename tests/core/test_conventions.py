"""The conventions of docs/conventions.md, checked once."""

from __future__ import annotations

import math

import numpy as np

from fewbeam import PolarGrid, SonarGeometry


def test_azimuth_positive_to_starboard_elevation_positive_up() -> None:
    g = SonarGeometry.paper_9beam()
    by_name = dict(zip(g.beam_names, g.beams, strict=True))
    assert by_name["H+2"].azimuth_rad > 0  # starboard
    assert by_name["H-2"].azimuth_rad < 0  # port
    assert by_name["V+2"].elevation_rad > 0  # up
    np.testing.assert_allclose(
        by_name["H+1"].unit_vector_body,
        [math.cos(math.radians(15)), math.sin(math.radians(15)), 0.0],
        atol=1e-15,
    )
    np.testing.assert_allclose(
        by_name["V+1"].unit_vector_body,
        [math.cos(math.radians(15)), 0.0, -math.sin(math.radians(15))],
        atol=1e-15,
    )


def test_grid_indexing_is_c_order_over_az_el_range() -> None:
    grid = PolarGrid.from_geometry(SonarGeometry.paper_9beam())
    j, k, i = 3, 1, 17
    r = grid.range_centres_m[i]
    flat = grid.locate(r, grid.azimuth_centres_rad[j], grid.elevation_centres_rad[k])
    assert int(flat) == np.ravel_multi_index((j, k, i), grid.shape)
    assert int(flat) == (j * grid.n_el + k) * grid.n_r + i


def test_paper_bin_numbering() -> None:
    # The paper's r_i = (i - 1) l_c for its 1-based i: fewbeam's 0-based bin i starts at i * l.
    g = SonarGeometry.paper_9beam()
    for paper_i in (1, 2, 219):
        assert g.range_edges_m[paper_i - 1] == (paper_i - 1) * g.bin_length_m
