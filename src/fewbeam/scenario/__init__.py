"""Closed-loop scenarios: configuration, the runner (vehicle → sonar → avoider → autopilot)
and the metrics of a run. Needs the ``tools`` extra for configuration files and outputs.

:func:`load_scenario` reads and validates a TOML scenario (a path or the name of a shipped
one), :func:`run_scenario` runs it and writes ``run.nc`` and ``summary.json``, and the figures
of the function handed in (:class:`RunFigures`, e.g. :func:`fewbeam.plots.run_figures`).
The pieces are public too: :func:`build_run_setup` turns a scenario into a
:class:`RunSetup`, :func:`run_closed_loop` runs that into a :class:`RunRecord`, and
:func:`run_metrics` measures a record.
"""

from fewbeam.scenario._config import (
    AvoiderSection,
    HelmConfig,
    KinematicVehicleConfig,
    Scenario,
    VehicleConfig,
)
from fewbeam.scenario._config_build import (
    TRAJECTORY_FIT_SEED,
    WORLD_STREAM,
    AvoiderTables,
    build_acoustics,
    build_avoider_config,
    build_geometry,
    build_helm,
    build_initial_state,
    build_mission,
    build_navigation_noise,
    build_run_setup,
    build_vehicle,
    build_world,
)
from fewbeam.scenario._config_load import (
    list_scenarios,
    load_scenario,
    override_scenario,
    scenario_from_dict,
    scenario_source,
    scenario_to_dict,
    shipped_scenario_names,
)
from fewbeam.scenario._figures import RunFigures
from fewbeam.scenario._metrics import in_corridor, path_deviation_m, run_metrics
from fewbeam.scenario._output import record_to_run_log, settings_json, write_run_outputs
from fewbeam.scenario._run import run_scenario
from fewbeam.scenario._runner import NavigationNoise, RunRecord, RunSetup, run_closed_loop

__all__ = [
    "TRAJECTORY_FIT_SEED",
    "WORLD_STREAM",
    "AvoiderSection",
    "AvoiderTables",
    "HelmConfig",
    "KinematicVehicleConfig",
    "NavigationNoise",
    "RunFigures",
    "RunRecord",
    "RunSetup",
    "Scenario",
    "VehicleConfig",
    "build_acoustics",
    "build_avoider_config",
    "build_geometry",
    "build_helm",
    "build_initial_state",
    "build_mission",
    "build_navigation_noise",
    "build_run_setup",
    "build_vehicle",
    "build_world",
    "in_corridor",
    "list_scenarios",
    "load_scenario",
    "override_scenario",
    "path_deviation_m",
    "record_to_run_log",
    "run_closed_loop",
    "run_metrics",
    "run_scenario",
    "scenario_from_dict",
    "scenario_source",
    "scenario_to_dict",
    "settings_json",
    "shipped_scenario_names",
    "write_run_outputs",
]
