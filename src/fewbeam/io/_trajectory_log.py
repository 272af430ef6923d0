"""The decision's trajectory model fitted to a recorded run log, and written as TOML.

A run log holds the navigation (``Platform``) and the avoider's action per ping
(``Avoidance``). Wherever the avoider held one action while it had control, the vehicle
flew that action's step response; :func:`fewbeam.vehicle.fit_held_manoeuvres` fits the
model to those segments. ``fewbeam fit-trajectories LOG`` prints the result as the
``[avoider.trajectories]`` table of a scenario file (``docs/cli.md``).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from fewbeam.decision import TrajectoryModel
from fewbeam.errors import InputError
from fewbeam.io._netcdf import read_run_log
from fewbeam.io._runlog import RunLog
from fewbeam.vehicle import TrajectoryFit, fit_held_manoeuvres

__all__ = ["fit_trajectory_log", "fit_trajectory_model", "trajectory_model_toml"]

#: Library field suffixes in radians and the scenario key suffixes in degrees.
_DEGREE_SUFFIXES = (("_rps", "_deg_s"), ("_rad", "_deg"))


def fit_trajectory_log(
    log: RunLog | str | os.PathLike[str], *, min_duration_s: float = 2.0
) -> TrajectoryFit:
    """Fit the decision's trajectory model to the manoeuvres held in a run log.

    Parameters
    ----------
    log
        A run log, or the path of a NetCDF run log (read with :func:`read_run_log`).
    min_duration_s
        Shortest held action used (s).

    Returns
    -------
    TrajectoryFit
        The model, with a note per parameter on where it came from.

    Raises
    ------
    FileFormatError
        The file is not a readable run log.
    InputError
        The log has no ``Avoidance`` group, no heading, pitch or speed, or no action held
        long enough to fit from; the message names the log and what is missing.
    """
    if isinstance(log, RunLog):
        run, name = log, log.provenance.source or "the run log"
    else:
        run, name = read_run_log(log), str(Path(log))
    if run.avoidance is None:
        raise InputError(
            f"{name}: no Avoidance group: the actions the avoider held are unknown, so "
            "there is no manoeuvre to fit a trajectory model from"
        )
    nav = run.navigation
    missing = [
        col
        for col in ("heading_rad", "pitch_rad", "speed_mps")
        if nav.n_nav == 0 or bool(np.isnan(nav.column(col)).all())
    ]
    if missing:
        raise InputError(
            f"{name}: the Platform navigation has no {', '.join(missing)}; a trajectory "
            "model needs heading, pitch and speed"
        )
    idx = nav.nearest_index(run.ping_time_s)
    av = run.avoidance
    return fit_held_manoeuvres(
        run.ping_time_s,
        nav.column("heading_rad")[idx],
        nav.column("pitch_rad")[idx],
        nav.column("speed_mps")[idx],
        av.action,
        av.takeover,
        sway_mps=nav.column("sway_mps")[idx],
        heave_mps=nav.column("heave_mps")[idx],
        yaw_rate_rps=nav.column("yaw_rate_rps")[idx],
        min_duration_s=min_duration_s,
        source=name,
    )


def fit_trajectory_model(
    log: RunLog | str | os.PathLike[str], *, min_duration_s: float = 2.0
) -> TrajectoryModel:
    """The trajectory model of :func:`fit_trajectory_log`, without the notes."""
    return fit_trajectory_log(log, min_duration_s=min_duration_s).model


def _scenario_key(name: str) -> tuple[str, bool]:
    for rad, deg in _DEGREE_SUFFIXES:
        if name.endswith(rad):
            return name.removesuffix(rad) + deg, True
    return name, False


def _toml_float(value: float) -> str:
    text = repr(float(f"{value:.4g}"))
    return text if math.isfinite(value) else "nan"


def trajectory_model_toml(
    model: TrajectoryModel, notes: Mapping[str, str] | None = None, *, title: str = ""
) -> str:
    """A trajectory model as the ``[avoider.trajectories]`` table of a scenario file.

    Angles become degrees (keys ending ``_deg``, ``_deg_s``); ``source = "manual"`` so that
    the numbers are used as they stand. Each key's note, if any, follows as a comment.

    Examples
    --------
    >>> print(trajectory_model_toml(TrajectoryModel()).splitlines()[2])
    turn_rate_deg_s = 10.0
    """
    lines = [f"# {title}"] if title else []
    lines += ["[avoider.trajectories]", 'source = "manual"']
    notes = notes or {}
    for f in dataclasses.fields(TrajectoryModel):
        key, degrees = _scenario_key(f.name)
        value = float(getattr(model, f.name))
        text = f"{key} = {_toml_float(math.degrees(value) if degrees else value)}"
        note = notes.get(f.name)
        lines.append(f"{text}  # {note}" if note else text)
    return "\n".join(lines) + "\n"
