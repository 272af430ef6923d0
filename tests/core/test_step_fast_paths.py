"""The avoider's unchecked per-ping paths give what the checked public parts give.

``Avoider.step`` calls its parts with ``check=False`` (its own state is valid by
construction) and screens a clean ping without per-sample masks. These tests compare it
ping by ping with the pipeline rebuilt from the public, checked calls
(``fewbeam.bench.AvoiderParts``, which the benchmark times), so that a fast path can never
drift from the documented behaviour.
"""

from __future__ import annotations

import numpy as np
import pytest

from fewbeam import Avoider, AvoiderConfig, Ping, SonarGeometry
from fewbeam.bench import WAYPOINT, AvoiderParts, StepSequence
from fewbeam.map import PolarMap
from fewbeam.measurement import BackgroundEstimator, MeasurementModel, log_likelihood_ratio
from fewbeam.measurement._likelihood import llr_values
from fewbeam.motion import MotionDistribution, Propagator

G = SonarGeometry.paper_9beam()


def _with_holes(ping: Ping, i: int, rng: np.random.Generator) -> Ping:
    """Every seventh ping loses a few samples of one beam (NaN), the others as they are."""
    if i % 7 != 3:
        return ping
    level = np.array(ping.level_db)
    level[rng.integers(0, G.n_beams), rng.integers(0, G.n_bins, 5)] = np.nan
    return Ping(ping.t_s, level)


@pytest.mark.parametrize("representation", ["2x2d", "3d"])
@pytest.mark.parametrize("holes", [False, True])
def test_step_matches_the_checked_parts(representation: str, holes: bool) -> None:
    # The bench's scripted sequence: a new velocity every ping, an echo 20 dB over the
    # background closing in the centre beam from 45 m after 50 pings.
    # The bench's pipeline screens nothing: boat-noise rejection (a screening) is off.
    cfg = AvoiderConfig(representation=representation, boat_noise_rejection=False)  # type: ignore[arg-type]
    seq = StepSequence.make(G, 260, seed=3)
    av, parts = Avoider(G, cfg), AvoiderParts(G, cfg)
    rng = np.random.default_rng(4)
    takeovers = 0
    for i, (nav, clean) in enumerate(zip(seq.navs, seq.pings(), strict=True)):
        ping = _with_holes(clean, i, rng) if holes else clean
        d = av.step(ping, nav, WAYPOINT)
        parts.propagate(nav)
        parts.update(ping)
        expected = parts.choose(nav)
        takeovers += d.takeover
        assert d.takeover == expected.takeover
        for action, p in expected.collision_probability.items():
            assert d.collision_probability[action] == pytest.approx(p, rel=1e-9, abs=1e-15)
    assert takeovers > 0  # the echo came close enough to matter


def test_unchecked_propagate_equals_checked() -> None:
    pm = PolarMap(G)
    rng = np.random.default_rng(0)
    dist = MotionDistribution.normal([1.5, 0.05, 0.0, 0.02, 0.01], [0.05, 0.05, 0.05, 0.01, 0.01])
    for grid in pm.grids:
        prop = Propagator(grid.grid)
        p = rng.uniform(1e-7, 0.9, grid.grid.shape)
        a = prop.propagate(p, dist, 0.1, 1e-6)
        b = prop.propagate(p, dist, 0.1, 1e-6, check=False)
        np.testing.assert_array_equal(a, b)
        assert a.min() >= 0.0
        assert a.max() <= 1.0
        grid.set_probability(a)
        reference = grid.log_odds.copy()
        grid.set_probability(b, check=False)
        np.testing.assert_array_equal(grid.log_odds, reference)
        view = grid.probability(copy=False)
        assert not view.flags.writeable
        np.testing.assert_array_equal(view, grid.probability())


def test_unchecked_llr_and_map_update_equal_checked() -> None:
    rng = np.random.default_rng(1)
    model = MeasurementModel(sensitivity_db=7.0, saturation_db=95.0)
    z = 60.0 + 10.0 * np.log10(rng.standard_exponential((G.n_beams, G.n_bins))) * 3.0
    z[0, :5] = np.nan
    mu0 = np.full_like(z, 60.0)
    mu0[1, 10:20] = np.nan
    res = log_likelihood_ratio(z, mu0, model)
    np.testing.assert_array_equal(llr_values(z, mu0, model, 7.0, res.valid, res.saturated), res.llr)
    checked, unchecked = PolarMap(G), PolarMap(G)
    checked.add_beam_log_likelihood_ratio(res.llr, res.valid)
    unchecked.add_beam_log_likelihood_ratio(np.array(res.llr), check=False)
    for a, b in zip(checked.grids, unchecked.grids, strict=True):
        np.testing.assert_array_equal(a.log_odds, b.log_odds)


def test_unchecked_background_update_equals_checked() -> None:
    rng = np.random.default_rng(2)
    a, b = BackgroundEstimator(G.n_beams, G.n_bins), BackgroundEstimator(G.n_beams, G.n_bins)
    for i in range(40):
        z = 60.0 + 10.0 * np.log10(rng.standard_exponential((G.n_beams, G.n_bins)))
        if i % 5 == 2:
            z[3, 100:104] = np.nan
        exclude = np.zeros(z.shape, dtype=bool)
        exclude[i % G.n_beams, i] = True
        a.update(z, 0.1 * i, exclude=exclude)
        b.update(z, 0.1 * i, exclude=exclude, check=False)
        np.testing.assert_array_equal(a.background_db, b.background_db)
    view = b.background_db_view()
    assert not view.flags.writeable
    np.testing.assert_array_equal(view, a.background_db)
