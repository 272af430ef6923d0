"""Vehicle inputs that float() would take but are not numbers (a string, a bool) are refused."""

from __future__ import annotations

import pytest

from fewbeam.errors import ConfigError, InputError
from fewbeam.vehicle import Remus100, lawnmower


@pytest.mark.parametrize("speed", ["1.5", True, float("inf"), -1.0])
def test_trim_rpm_refuses_what_is_not_a_finite_speed(speed: object) -> None:
    with pytest.raises(InputError, match="trim_rpm: speed_mps must be finite and >= 0"):
        Remus100().trim_rpm(speed)  # type: ignore[arg-type]


@pytest.mark.parametrize(("depth", "heading"), [("10", 0.0), (10.0, "0"), (True, 0.0)])
def test_lawnmower_refuses_a_depth_or_heading_that_is_not_a_number(
    depth: object, heading: object
) -> None:
    with pytest.raises(ConfigError, match="lawnmower: heading_rad and depth_m must be finite"):
        lawnmower([0, 0, 0], heading, 100.0, 20.0, 2, depth)  # type: ignore[arg-type]
