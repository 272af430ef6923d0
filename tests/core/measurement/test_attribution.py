"""Cross-beam attribution: leakage explained away, real echoes kept (issue 12, cause 1)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fewbeam.errors import ConfigError
from fewbeam.measurement import CrossBeamAttribution, MeasurementModel, leakage_envelope
from fewbeam.measurement._likelihood import llr_values
from fewbeam.sonar import BeamPatterns, SonarGeometry

G = SonarGeometry.paper_9beam()
MODEL = MeasurementModel(sensitivity_db=7.0)
ATT = CrossBeamAttribution(G)
PATTERNS = BeamPatterns.from_geometry(G)
FloatArray = npt.NDArray[np.float64]


def _direction(az_deg: float, el_deg: float) -> FloatArray:
    a, e = math.radians(az_deg), math.radians(el_deg)
    return np.array([[math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), -math.sin(e)]])


def _pings(
    rng: np.random.Generator, n: int, echoes: list[tuple[float, float, float]], bg_db: float = 60.0
) -> FloatArray:
    """``n`` pings of one bin, ``(n, n_beams)`` dB: the simulator's coherent model.

    Each echo ``(az_deg, el_deg, snr_db)`` is one scatterer with one circular Gaussian
    amplitude per ping shared by every beam, seen through each beam's two-way amplitude
    pattern (``snr_db`` on the axis of a beam pointing at it); the background is circular
    Gaussian, independent per beam.
    """
    b = 10 ** (bg_db / 10)
    s = np.sqrt(b / 2) * (
        rng.standard_normal((n, G.n_beams)) + 1j * rng.standard_normal((n, G.n_beams))
    )
    for az, el, snr in echoes:
        amp = np.sqrt(PATTERNS.two_way(_direction(az, el))[:, 0] * b * 10 ** (snr / 10))
        a = (rng.standard_normal(n) + 1j * rng.standard_normal(n)) / math.sqrt(2)
        s += a[:, None] * amp[None, :]
    out: FloatArray = 10 * np.log10(np.abs(s) ** 2)
    return out


def _evidence(level: FloatArray, bg_db: float = 60.0) -> tuple[FloatArray, FloatArray]:
    """Per-beam and joint evidence of pings ``(n, n_beams)``, each ``(n, n_beams)``."""
    z = level.T
    bg = np.full_like(z, bg_db)
    per_beam = llr_values(z, bg, MODEL, MODEL.sensitivity_db, None, None)
    joint = ATT.evidence(z, bg, MODEL, MODEL.sensitivity_db, None, None, per_beam)
    return per_beam.T, joint.T


def _col(name: str) -> int:
    return G.beam_index(name)


def test_bright_echo_dead_ahead_stays_in_the_centre_sector() -> None:
    """The issue's head_on_sphere levels (C +58 dB): only C keeps its evidence."""
    rng = np.random.default_rng(0)
    per_beam, joint = _evidence(_pings(rng, 400, [(0.0, 0.0, 58.0)]))
    c = _col("C")
    # Per beam, every neighbour reads the leakage as an obstacle, ping after ping.
    for name in ("H-1", "H+1", "V-1", "V+1"):
        assert np.mean(per_beam[:, _col(name)] > 5.0) > 0.99, name
    assert np.mean(joint[:, c] > 5.0) > 0.99
    others = np.delete(joint, c, axis=1)
    assert others.max() < 0.5  # at most a trace of evidence, far below one cap (8 nats)
    assert others.mean() < 0.0


def test_a_weak_echo_is_scored_as_the_paper_does() -> None:
    """Bins whose strongest beam is below the threshold keep the per-beam evidence."""
    rng = np.random.default_rng(1)
    level = _pings(rng, 300, [(15.0, 0.0, 4.0)])
    per_beam, joint = _evidence(level)
    quiet = level.max(axis=1) - 60.0 < ATT_THRESHOLD_DB
    assert quiet.sum() > 100
    np.testing.assert_array_equal(joint[quiet], per_beam[quiet])


ATT_THRESHOLD_DB = MeasurementModel().attribution_min_excess_db


def test_two_scatterers_at_one_range_both_stay() -> None:
    """Two pilings straddling the track (H-1 and H+1 at the same range) are both kept."""
    rng = np.random.default_rng(2)
    _, joint = _evidence(_pings(rng, 300, [(-12.0, 0.0, 30.0), (12.0, 0.0, 30.0)]))
    for name in ("H-1", "H+1"):
        assert np.mean(joint[:, _col(name)] > 5.0) > 0.95, name


def test_an_echo_on_a_sector_edge_stays_in_both_sectors() -> None:
    """On the edge between C and V+1 both beams see the scatterer equally: both keep it."""
    rng = np.random.default_rng(3)
    _, joint = _evidence(_pings(rng, 300, [(0.0, 5.0, 30.0)]))
    for name in ("C", "V+1"):
        assert np.mean(joint[:, _col(name)] > 5.0) > 0.95, name


def test_never_more_evidence_of_an_obstacle_than_the_per_beam_model() -> None:
    """Where the joint reading says "occupied" the per-beam one says so at least as much;
    leakage-masked samples lose their evidence both ways (it tends to 0)."""
    rng = np.random.default_rng(4)
    for az, el, snr in [(0, 0, 40), (20, 0, 25), (3, -3, 50), (-35, 0, 35), (0, -30, 20)]:
        per_beam, joint = _evidence(_pings(rng, 100, [(az, el, snr)]))
        assert np.all(joint <= np.maximum(per_beam, 0.0) + 1e-12)


def _oracle(
    level: FloatArray, bg: FloatArray, envelope: FloatArray, threshold_db: float
) -> FloatArray:
    """The greedy explanation written out bin by bin and beam by beam."""
    n_beams, n_bins = level.shape
    per_beam = llr_values(level, bg, MODEL, MODEL.sensitivity_db, None, None)
    out = per_beam.copy()
    r = 10 ** (MODEL.sensitivity_db / 10)
    for i in range(n_bins):
        ex_db = level[:, i] - bg[:, i]
        if ex_db.max() < threshold_db:
            continue
        b_lin = 10 ** (bg[:, i] / 10)
        excess = np.maximum(10 ** (level[:, i] / 10) - b_lin, 0.0)
        leak = np.zeros(n_beams)
        sources: list[int] = []
        for b in sorted(range(n_beams), key=lambda k: -ex_db[k]):
            if excess[b] > leak[b]:
                sources.append(b)
                for j in range(n_beams):
                    leak[j] += envelope[j, b] * excess[b]
        for j in range(n_beams):
            if j in sources or leak[j] <= 0.0:
                continue
            m0 = b_lin[j] + leak[j]
            m1 = r * b_lin[j] + leak[j]
            x = 10 ** (level[j, i] / 10)
            value = math.log(m0 / m1) + x * (1 / m0 - 1 / m1)
            value = min(MODEL.max_abs_llr, max(-MODEL.max_abs_llr, value))
            out[j, i] = min(value, -(math.log(r) - 1 + 1 / r))  # a background sample
    return out


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), snr=st.floats(5.0, 60.0))
def test_matches_the_loop_oracle(seed: int, snr: float) -> None:
    rng = np.random.default_rng(seed)
    az, el = rng.uniform(-40, 40), rng.uniform(-40, 40)
    level = _pings(rng, 12, [(az, el, snr)], bg_db=float(rng.uniform(40, 80))).T
    bg = np.full_like(level, float(np.median(level)) - 2.0)
    per_beam = llr_values(level, bg, MODEL, MODEL.sensitivity_db, None, None)
    got = ATT.evidence(level, bg, MODEL, MODEL.sensitivity_db, None, None, per_beam)
    np.testing.assert_allclose(got, _oracle(level, bg, ATT.envelope, ATT_THRESHOLD_DB), atol=1e-9)


def test_missing_samples_and_backgrounds_are_left_alone() -> None:
    rng = np.random.default_rng(5)
    level = _pings(rng, 20, [(0.0, 0.0, 40.0)]).T
    level[_col("H+1"), :5] = np.nan
    bg = np.full_like(level, 60.0)
    bg[_col("V-1"), 5:10] = np.nan
    valid = np.isfinite(level) & np.isfinite(bg)
    per_beam = llr_values(level, bg, MODEL, MODEL.sensitivity_db, valid, None)
    got = ATT.evidence(level, bg, MODEL, MODEL.sensitivity_db, valid, None, per_beam)
    assert np.all(got[~valid] == 0.0)
    assert np.all(np.isfinite(got))


def test_envelope_is_symmetric_for_the_symmetric_cross() -> None:
    r = leakage_envelope(G)
    mirror = [
        G.beam_index(n) for n in ("H+2", "H+1", "C", "H-1", "H-2", "V-2", "V-1", "V+1", "V+2")
    ]
    np.testing.assert_allclose(r[np.ix_(mirror, mirror)], r, rtol=1e-9)
    assert np.all(np.diag(r) == 1.0)
    assert np.all(ATT.envelope <= 10 ** (-6.0 / 10) + 1e-12 + np.eye(G.n_beams))


def test_a_single_beam_sonar_is_unchanged() -> None:
    single = SonarGeometry.single_beam()
    att = CrossBeamAttribution(single)
    level = np.array([[80.0, 60.0]])
    bg = np.full_like(level, 60.0)
    per_beam = llr_values(level, bg, MODEL, 7.0, None, None)
    np.testing.assert_array_equal(
        att.evidence(level, bg, MODEL, 7.0, None, None, per_beam), per_beam
    )


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"min_excess_db": -1.0}, "attribution_min_excess_db"),
        ({"max_leakage_db": 1.0}, "max_leakage_db"),
    ],
)
def test_bad_settings_are_named(kwargs: dict[str, float], key: str) -> None:
    with pytest.raises(ConfigError, match=key):
        CrossBeamAttribution(G, **kwargs)


def test_model_rejects_an_unknown_attribution() -> None:
    with pytest.raises(ConfigError, match="attribution"):
        MeasurementModel(attribution="monopulse")  # type: ignore[arg-type]
