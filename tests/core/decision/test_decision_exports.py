"""The public names of fewbeam.decision exist, are documented, and document their fields."""

from __future__ import annotations

import dataclasses
import inspect

import pytest

import fewbeam.decision as decision


def test_exports_exist_and_are_documented() -> None:
    assert sorted(decision.__all__) == decision.__all__
    for name in decision.__all__:
        obj = getattr(decision, name)
        if name != "ACTIONS":
            assert inspect.getdoc(obj), f"{name} has no docstring"
    assert decision.ACTIONS == ("straight", "left", "right", "up", "down")


@pytest.mark.parametrize(
    "cls",
    [decision.DecisionConfig, decision.TrajectoryModel, decision.DecisionResult],
)
def test_every_field_is_documented(cls: type) -> None:
    doc = inspect.getdoc(cls) or ""
    for f in dataclasses.fields(cls):
        assert f.name in doc, f"{cls.__name__}.{f.name} is not documented"
