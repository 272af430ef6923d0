"""Campaign files: loading, shipped names, one-line errors naming file and key."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
from campaign_helpers import toy_table

from fewbeam.campaign import (
    campaign_fingerprint,
    campaign_from_dict,
    campaign_to_dict,
    load_campaign,
    shipped_campaign_names,
)
from fewbeam.errors import ConfigError

pytestmark = pytest.mark.tools


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "c.toml"
    p.write_text(text, encoding="utf-8")
    return p


def test_beams_is_shipped_and_answers_the_question() -> None:
    assert "beams" in shipped_campaign_names()
    c = load_campaign("beams")
    assert c.grid_factors == {"layout": ("single", "h3", "h5", "cross9")}
    assert c.campaign.encounters_per_cell >= 200
    assert c.campaign.avoidance


def test_round_trip_and_fingerprint() -> None:
    c = load_campaign("beams")
    again = campaign_from_dict(campaign_to_dict(c))
    assert again == c
    assert campaign_fingerprint(again) == campaign_fingerprint(c)
    table = campaign_to_dict(c)
    table["campaign"]["description"] = "another text"
    assert campaign_fingerprint(campaign_from_dict(table)) == campaign_fingerprint(c)
    table["campaign"]["master_seed"] += 1
    assert campaign_fingerprint(campaign_from_dict(table)) != campaign_fingerprint(c)


def test_misspelled_key_names_file_and_key(tmp_path: Path) -> None:
    p = _write(
        tmp_path,
        '[campaign]\nname = "x"\nencounters_per_cell = 2\n[base]\nspeed_mp = 1.0\n',
    )
    with pytest.raises(
        ConfigError, match=r"c\.toml: base\.speed_mp: unknown key; did you mean 'speed_mps'\?"
    ):
        load_campaign(p)


def test_bad_grid_value_is_named_with_its_index() -> None:
    t = toy_table()
    t["factors"]["grid"]["c_d"] = [0.5, 1.5]
    with pytest.raises(ConfigError, match=r"toy\.toml: factors\.grid\.c_d\[1\]: .*<= 1") as info:
        campaign_from_dict(t, "toy.toml")
    assert len(str(info.value).splitlines()) == 1


def test_bad_layout_name() -> None:
    t = toy_table(layouts=("single", "h4"))
    with pytest.raises(ConfigError, match=r"factors\.grid\.layout\[1\]"):
        campaign_from_dict(t, "toy.toml")


def test_each_problem_on_its_own_line() -> None:
    t = toy_table()
    t["base"]["speed_mps"] = -1.0
    t["campaign"]["encounters_per_cell"] = 0
    with pytest.raises(ConfigError) as info:
        campaign_from_dict(t, "toy.toml")
    lines = str(info.value).splitlines()
    assert len(lines) == 2
    assert all(line.startswith("toy.toml: ") for line in lines)
    assert {line.split(": ")[1] for line in lines} == {
        "base.speed_mps",
        "campaign.encounters_per_cell",
    }


def test_factor_in_grid_and_random_is_refused() -> None:
    t = toy_table()
    t["factors"]["random"] = {"layout": {"choice": ["single"]}}
    with pytest.raises(
        ConfigError, match=r"toy\.toml: factors\.random\.layout: expected a factor in"
    ):
        campaign_from_dict(t, "toy.toml")


def test_uniform_needs_low_below_high() -> None:
    t = toy_table()
    t["factors"]["random"] = {"sensitivity_db": {"uniform": [7.0, 4.0]}}
    with pytest.raises(ConfigError, match=r"factors\.random\.sensitivity_db"):
        campaign_from_dict(t, "toy.toml")


def test_random_draw_needs_exactly_one_form() -> None:
    t = toy_table()
    t["factors"]["random"] = {"c_d": {"uniform": [0.1, 0.2], "choice": [0.3]}}
    with pytest.raises(ConfigError, match=r"factors\.random\.c_d: .*exactly one"):
        campaign_from_dict(t, "toy.toml")


def test_off_track_offsets_must_miss() -> None:
    t = toy_table(miss_lateral_m=[0.5, 3.0])
    with pytest.raises(ConfigError, match=r"encounter\.miss_lateral_m: expected a low end above"):
        campaign_from_dict(t, "toy.toml")


def test_vehicle_below_the_bottom() -> None:
    t = copy.deepcopy(toy_table())
    t["base"]["depth_m"] = 40.0
    with pytest.raises(ConfigError, match=r"toy\.toml: base\.depth_m: expected a depth above"):
        campaign_from_dict(t, "toy.toml")


def test_unknown_shipped_name() -> None:
    with pytest.raises(ConfigError, match="no shipped campaign of that name; did you mean 'beams'"):
        load_campaign("beamz")


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such file"):
        load_campaign(tmp_path / "nope.toml")


def test_invalid_toml(tmp_path: Path) -> None:
    p = _write(tmp_path, "[campaign\nname = 1\n")
    with pytest.raises(ConfigError, match=r"c\.toml: line 1, column \d+: invalid TOML"):
        load_campaign(p)
