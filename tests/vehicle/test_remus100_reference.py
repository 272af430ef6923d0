"""Remus100 against the open-loop manoeuvres of the release it follows (tests/data CSV).

The reference values are Fossen's REMUS 100 model at PythonVehicleSimulator commit c717e07
(remus100.py as of 7e1db8e), run with its own Euler integrator at 0.02 s; our model runs its
RK4 at 0.05 s, sampled every 0.1 s, and is post-processed the same way (means over 90-120 s,
turning diameter by a circle fit over 60-120 s). Steady speeds are equilibria of the same
thrust and resistance, so they must agree to the printed digit; turn rates and diameters
within 10 % (issue 13; measured within 0.2 %), stern-plane pitch and depth rate within 2 %
(measured within 0.1 %). The release's positive stern plane pitches nose down, ours nose
up: its +δ_s is our −δ_s.
"""

from __future__ import annotations

import csv
import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from fewbeam.vehicle import Remus100, Remus100Controls, VehicleState

CSV = Path(__file__).resolve().parents[1] / "data" / "remus100_fossen_c717e07.csv"
SAMPLE_S = 0.1
DURATION_S = 120.0


def _rows(manoeuvre: str, quantity: str) -> list[dict[str, str]]:
    with CSV.open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    return [r for r in rows if r["manoeuvre"] == manoeuvre and r["quantity"] == quantity]


def _circle_diameter_m(x: np.ndarray, y: np.ndarray) -> float:
    """Least-squares circle through (x, y): x² + y² = 2 x_c x + 2 y_c y + c (Kåsa 1976)."""
    design = np.column_stack([x, y, np.ones_like(x)])
    sol = np.linalg.lstsq(design, x * x + y * y, rcond=None)[0]
    xc, yc = 0.5 * sol[0], 0.5 * sol[1]
    return 2.0 * math.sqrt(sol[2] + xc * xc + yc * yc)


@cache
def _manoeuvre(rpm: float, rudder_deg: float, stern_deg: float) -> dict[str, float]:
    """Steady values of a 120 s open-loop run from 1.5 m/s at 10 m, shaft at ``rpm``."""
    auv = Remus100()
    auv.reset(Remus100Controls(0.0, 0.0, rpm))
    cmd = Remus100Controls(math.radians(rudder_deg), math.radians(stern_deg), rpm)
    s = VehicleState.initial([0.0, 0.0, 10.0], 0.0, 1.5)
    rows = []
    for _ in range(round(DURATION_S / SAMPLE_S)):
        s = auv.step(s, cmd, SAMPLE_S)
        rows.append([s.t_s, *s.position_ned_m, s.pitch_rad, *s.velocity_body_mps, s.yaw_rate_rps])
    t, x, y, z, theta, u, _, _, r = np.array(rows).T
    late = t >= 90.0 - 1e-9
    turning = t >= 60.0 - 1e-9
    return {
        "surge_speed": float(u[late].mean()),
        "yaw_rate": math.degrees(float(r[late].mean())),
        "turning_diameter": _circle_diameter_m(x[turning], y[turning]),
        "steady_pitch": math.degrees(float(theta[late].mean())),
        "depth_rate": float(np.polyfit(t[late], z[late], 1)[0]),
    }


def _reference(row: dict[str, str], quantity: str, setting: str) -> float:
    """The CSV value of ``quantity`` for the manoeuvre of ``row`` (same rpm and ``setting``)."""
    return next(
        float(r["value"])
        for r in _rows(row["manoeuvre"], quantity)
        if (r["rpm"], r[setting]) == (row["rpm"], row[setting])
    )


@pytest.mark.parametrize("row", _rows("straight", "surge_speed"), ids=lambda r: r["rpm"])
def test_steady_speed_matches_the_release_to_the_printed_digit(row: dict[str, str]) -> None:
    got = _manoeuvre(float(row["rpm"]), 0.0, 0.0)["surge_speed"]
    assert f"{got:.3f}" == row["value"]


@pytest.mark.parametrize("quantity", ["yaw_rate", "turning_diameter"])
@pytest.mark.parametrize(
    "row",
    _rows("turn", "yaw_rate"),
    ids=lambda r: f"{r['rpm']}rpm-{r['rudder_deg']}deg",
)
def test_turn_matches_the_release_within_10_percent(row: dict[str, str], quantity: str) -> None:
    # positive rudder turns to starboard in both; the 20 deg rows are clipped at 15 deg in both
    ref = _reference(row, quantity, "rudder_deg")
    got = _manoeuvre(float(row["rpm"]), float(row["rudder_deg"]), 0.0)
    assert got["yaw_rate"] > 0.0
    assert got[quantity] == pytest.approx(ref, rel=0.10)


@pytest.mark.parametrize("quantity", ["steady_pitch", "depth_rate"])
@pytest.mark.parametrize(
    "row",
    _rows("stern_step", "steady_pitch"),
    ids=lambda r: f"{r['rpm']}rpm-{r['stern_deg']}deg",
)
def test_stern_plane_step_matches_the_release(row: dict[str, str], quantity: str) -> None:
    ref = _reference(row, quantity, "stern_deg")
    # the release's +δ_s (nose down) is our −δ_s: nose down (negative pitch), diving
    got = _manoeuvre(float(row["rpm"]), 0.0, -float(row["stern_deg"]))
    assert got["steady_pitch"] < 0.0
    assert got["depth_rate"] > 0.0
    assert abs(got[quantity]) == pytest.approx(ref, rel=0.02)


def test_reference_file_names_its_source_and_rows() -> None:
    head = CSV.read_text(encoding="utf-8")
    assert "commit c717e07" in head
    assert "7e1db8e" in head
    assert len(_rows("straight", "surge_speed")) == 4
    assert len(_rows("turn", "turning_diameter")) == 4
    assert len(_rows("stern_step", "depth_rate")) == 3
