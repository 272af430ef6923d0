"""Readers of the reference CSV files in tests/data (comment lines start with '#')."""

from __future__ import annotations

import csv
from pathlib import Path

DATA_DIR = Path(__file__).resolve().parents[2] / "data"


def read_rows(name: str) -> list[dict[str, str]]:
    """Rows of ``tests/data/<name>`` as dicts of the raw strings (to keep printed digits)."""
    with (DATA_DIR / name).open(encoding="utf-8") as fh:
        lines = [line for line in fh if not line.startswith("#")]
    return list(csv.DictReader(lines))


def half_last_digit(printed: str) -> float:
    """Half of the last printed digit's place value: '4.40' -> 0.005, '125' -> 0.5."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0**-decimals


def constant(name: str) -> tuple[float, float]:
    """``(value, tolerance)`` of a row of acoustics_published_constants.csv."""
    for row in read_rows("acoustics_published_constants.csv"):
        if row["name"] == name:
            return float(row["value"]), float(row["tolerance"])
    raise KeyError(name)
