"""The vehicle package exports exactly its documented public names."""

from __future__ import annotations

import fewbeam.vehicle as vehicle
from fewbeam.vehicle import KinematicVehicle, Remus100Vehicle, Vehicle


def test_all_names_exist_and_are_sorted() -> None:
    assert sorted(vehicle.__all__) == list(vehicle.__all__)
    for name in vehicle.__all__:
        assert hasattr(vehicle, name), name


def test_public_names_are_documented() -> None:
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[2] / "docs" / "vehicle.md").read_text()
    for name in vehicle.__all__:
        assert f"`{name}" in doc, f"{name} missing from docs/vehicle.md"


def test_both_models_satisfy_the_vehicle_protocol() -> None:
    assert isinstance(KinematicVehicle(), Vehicle)
    assert isinstance(Remus100Vehicle(), Vehicle)
