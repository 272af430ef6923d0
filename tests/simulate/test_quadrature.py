"""Beam patterns, the angular quadrature and range binning of the simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam.acoustics import equivalent_two_way_beam_angle_sr, piston_beam_pattern
from fewbeam.simulate import BeamPatterns
from fewbeam.simulate._quadrature import beam_quadrature, box_bin_means
from fewbeam.sonar import SonarGeometry


def test_beam_widths_follow_from_the_piston_pattern() -> None:
    g = SonarGeometry.paper_9beam()
    pat = BeamPatterns.from_geometry(g)
    for row, beam in enumerate(g.beams):
        half = beam.azimuth_width_rad / 2
        # The 5 dB two-way contour: one-way pattern 10^-0.25 at the beam's edges.
        u0, ea, ee = pat.axes[row]
        for e in (ea, ee, -ea, -ee):
            d = math.cos(half) * u0 + math.sin(half) * e
            b = pat.one_way(d[None, :])[row, 0]
            assert 10 * math.log10(b) == pytest.approx(-2.5, abs=1e-9)
        assert pat.one_way(u0[None, :])[row, 0] == pytest.approx(1.0)
        assert pat.one_way(-u0[None, :])[row, 0] == 0.0  # behind the baffle


def test_quadrature_weights_integrate_the_two_way_pattern() -> None:
    g = SonarGeometry.paper_9beam()
    pat = BeamPatterns.from_geometry(g)
    q = beam_quadrature(pat)
    psi = q.weights_sr.sum(axis=1)
    want = np.asarray(equivalent_two_way_beam_angle_sr(pat.ka_az))
    np.testing.assert_allclose(psi, want, rtol=0.02)
    np.testing.assert_allclose(np.linalg.norm(q.directions, axis=-1), 1.0)
    # Weights are the pattern at the cell centres times positive solid angles.
    row = g.beam_index("C")
    theta = np.arccos(np.clip(q.directions[row] @ pat.axes[row, 0], -1, 1))
    b = np.asarray(piston_beam_pattern(pat.ka_az[row], theta))
    ratio = q.weights_sr[row] / (b * b)
    assert np.all(ratio[b > 1e-6] > 0)


def _slow_box_bins(start: float, stop: float, mass: float, n_bins: int) -> np.ndarray:
    out = np.zeros(n_bins)
    for k in range(n_bins):
        overlap = max(0.0, min(stop, k + 1) - max(start, k))
        out[k] = mass * overlap / (stop - start)
    return out


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.integers(0, 2),
            st.floats(0.0, 30.0),
            st.floats(1e-3, 10.0),
            st.floats(1e-3, 1e3),
        ),
        min_size=1,
        max_size=12,
    )
)
def test_box_bin_means_matches_a_slow_oracle(
    boxes: list[tuple[int, float, float, float]],
) -> None:
    n_bins = 25
    rows = np.array([b[0] for b in boxes])
    start = np.array([b[1] for b in boxes])
    stop = start + np.array([b[2] for b in boxes])
    mass = np.array([b[3] for b in boxes])
    got = box_bin_means(rows, start, stop, mass, 3, n_bins)
    want = np.zeros((3, n_bins))
    for r, a, b, m in zip(rows, start, stop, mass, strict=True):
        want[r] += _slow_box_bins(a, b, m, n_bins)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * mass.max())
