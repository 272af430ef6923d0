"""Cells, seeds and encounters: runs are pure functions of (campaign, index)."""

from __future__ import annotations

import numpy as np
import pytest
from campaign_helpers import toy_campaign, toy_table

from fewbeam.campaign import (
    PassiveHelm,
    build_setup,
    campaign_from_dict,
    cell_values,
    parse_run_id,
    run_spec,
    straight_path_clearance_m,
)
from fewbeam.campaign._analysis import wilson_interval
from fewbeam.errors import CampaignError

pytestmark = pytest.mark.tools


def _grid_campaign(**kw: object) -> object:
    t = toy_table(n_enc=3)
    t["factors"]["grid"] = {"sensitivity_db": [4.0, 7.0, 10.0], "layout": ["single", "h5"]}
    t["campaign"].update(kw)
    return campaign_from_dict(t)


def test_cells_follow_the_canonical_order_last_fastest() -> None:
    c = _grid_campaign()
    assert c.n_cells == 6
    assert c.n_runs == 18
    # canonical order: layout before sensitivity_db, whatever the file's order
    got = [tuple(cell_values(c, i).values()) for i in range(6)]
    assert got == [("single", 4.0), ("single", 7.0), ("single", 10.0),
                   ("h5", 4.0), ("h5", 7.0), ("h5", 10.0)]  # fmt: skip
    s = run_spec(c, 7)
    assert (s.cell, s.encounter_index, s.run_id) == (2, 1, "c0002-e000001")
    assert s.factors["sensitivity_db"] == 10.0
    assert s.factors["layout"] == "single"


def test_run_seed_comes_from_the_spawned_child_of_the_master_seed() -> None:
    c = _grid_campaign(paired_encounters=False)
    children = np.random.SeedSequence(c.campaign.master_seed).spawn(c.n_runs)
    for i in (0, 5, 17):
        state = children[i].spawn(2)[1].generate_state(2, np.uint32)
        assert run_spec(c, i).run_seed == (int(state[0]) << 31) ^ int(state[1])
        fresh = np.random.SeedSequence(c.campaign.master_seed).spawn(c.n_runs)[i]
        draws = np.random.default_rng(fresh.spawn(1)[0])
        assert run_spec(c, i).encounter.range_m == pytest.approx(draws.uniform(8.0, 10.0))


def test_specs_do_not_depend_on_the_order_they_are_made() -> None:
    c = _grid_campaign(paired_encounters=False)
    forward = [run_spec(c, i) for i in range(c.n_runs)]
    backward = [run_spec(c, i) for i in reversed(range(c.n_runs))][::-1]
    assert forward == backward
    assert len({s.run_seed for s in forward}) == c.n_runs
    assert len({s.encounter.range_m for s in forward}) == c.n_runs


def test_paired_encounters_meet_the_same_obstacles_with_their_own_noise() -> None:
    c = _grid_campaign(paired_encounters=True)
    a, b = run_spec(c, 1), run_spec(c, 1 + 3 * 4)
    assert a.encounter == b.encounter
    assert a.run_seed != b.run_seed


def test_on_track_share_matches_the_configured_fraction() -> None:
    c = toy_campaign(n_enc=2000, layouts=("single",), on_track_fraction=0.3)
    k = sum(run_spec(c, i).encounter.on_track for i in range(c.n_runs))
    lo, hi = wilson_interval(k, c.n_runs)
    assert lo <= 0.3 <= hi


def test_straight_path_clearance_separates_on_and_off_track() -> None:
    c = toy_campaign(n_enc=30, layouts=("single",))
    for i in range(c.n_runs):
        s = run_spec(c, i)
        setup = build_setup(c, s)
        clearance = straight_path_clearance_m(setup)
        if s.encounter.on_track:
            # dead on the track: the hull (0.15 m) passes through the 0.5 m sphere's centre
            assert clearance == pytest.approx(-0.65, abs=0.02)
        else:
            expected = np.hypot(s.encounter.lateral_m, s.encounter.vertical_m) - 0.65
            assert clearance == pytest.approx(expected, abs=0.02)
            assert clearance > 0


def test_avoidance_off_uses_a_passive_helm() -> None:
    c = toy_campaign(n_enc=1)
    assert isinstance(build_setup(c, run_spec(c, 0)).helm, PassiveHelm)
    t = toy_table(n_enc=1)
    t["campaign"]["avoidance"] = True
    on = campaign_from_dict(t)
    assert not isinstance(build_setup(on, run_spec(on, 0)).helm, PassiveHelm)


def test_setup_carries_the_factors() -> None:
    t = toy_table(n_enc=1, layouts=("cross9",))
    t["factors"]["random"] = {"sensitivity_db": {"uniform": [3.0, 5.0]}}
    t["base"]["motion_step_m"] = 0.03
    c = campaign_from_dict(t)
    s = run_spec(c, 0)
    setup = build_setup(c, s)
    assert setup.geometry.n_beams == 9
    assert 3.0 <= setup.avoider.measurement.sensitivity_db <= 5.0
    assert setup.avoider.measurement.sensitivity_db == s.factors["sensitivity_db"]
    assert setup.avoider.motion.displacement_step_m == 0.03
    assert setup.seed == s.run_seed


def test_boats_cross_the_track() -> None:
    t = toy_table(n_enc=4, layouts=("single",))
    t["factors"]["grid"]["boats"] = [False, True]
    c = campaign_from_dict(t)
    assert not build_setup(c, run_spec(c, 0)).world.boats
    s = run_spec(c, 4)
    assert s.factors["boats"]
    assert s.encounter.boat_crossing_time_s is not None
    (boat,) = build_setup(c, s).world.boats
    t_cross = s.encounter.boat_crossing_time_s
    assert boat.position_at(t_cross)[1] == pytest.approx(0.0, abs=1e-6)


def test_run_ids_parse_back_and_bad_ones_are_refused() -> None:
    c = _grid_campaign()
    assert parse_run_id(c, "c0002-e000001") == 7
    assert parse_run_id(c, "17") == 17
    with pytest.raises(CampaignError, match="expected an index in"):
        parse_run_id(c, "c0009-e000000")
    with pytest.raises(CampaignError, match="expected a run id"):
        parse_run_id(c, "run-7")
    with pytest.raises(CampaignError, match="expected one in"):
        run_spec(c, 18)


def test_an_imaging_fan_has_its_beams_and_the_base_bins() -> None:
    t = toy_table(n_enc=1, layouts=("fan16",))
    c = campaign_from_dict(t)
    g = build_setup(c, run_spec(c, 0)).geometry
    assert (g.n_beams, g.n_bins, g.max_range_m) == (16, 80, 20.0)
