"""Monte Carlo campaigns: many encounters, varied factors, results as Parquet (needs ``tools``).

A campaign file (TOML) gives a base encounter, the factors to vary (a grid and/or random
draws) and the number of encounters per cell. :func:`run_campaign` runs every run through
the closed loop — serially, on a local ``dask.distributed`` cluster, or on any Dask
scheduler — writes each finished run's row to Parquet at once, and, when all runs are done,
writes ``summary.json``, figures and ``report.md``. Running it again does only the missing
runs. Every run also says whether its obstacle was avoidable at all (:func:`avoidability`),
and the summary's ``safety`` block compares avoiders on those runs against the targets
(:func:`safety_summary`). See ``docs/campaigns.md``.

Examples
--------
>>> from fewbeam.campaign import load_campaign, run_spec
>>> c = load_campaign("beams")
>>> c.n_runs, run_spec(c, 0).run_id
(800, 'c0000-e000000')
"""

from fewbeam.campaign._analysis import (
    CampaignFigures,
    layout_order,
    summarise,
    wilson_interval,
    write_analysis,
)
from fewbeam.campaign._avoidability import (
    Avoidability,
    TurnResponse,
    avoidability,
    vehicle_turn_response,
)
from fewbeam.campaign._config import AVOIDER_KINDS, FACTORS, TARGET_KINDS, Campaign
from fewbeam.campaign._execute import CampaignProgress, CampaignResult, run_campaign, run_one
from fewbeam.campaign._load import (
    campaign_fingerprint,
    campaign_from_dict,
    campaign_to_dict,
    list_campaigns,
    load_campaign,
    shipped_campaign_names,
)
from fewbeam.campaign._plan import (
    Encounter,
    PassiveHelm,
    RunSpec,
    build_setup,
    cell_first_index,
    cell_values,
    n_obstacle_targets,
    obstacle_tables,
    parse_run_id,
    run_id,
    run_indices,
    run_location,
    run_spec,
    scenario_table,
    straight_path_clearance_m,
)
from fewbeam.campaign._progress import rich_progress
from fewbeam.campaign._run import RunFunction, closed_loop_run, execute_run
from fewbeam.campaign._safety import TARGETS, safety_summary
from fewbeam.campaign._store import SCHEMA, read_results

__all__ = [
    "AVOIDER_KINDS",
    "FACTORS",
    "SCHEMA",
    "TARGETS",
    "TARGET_KINDS",
    "Avoidability",
    "Campaign",
    "CampaignFigures",
    "CampaignProgress",
    "CampaignResult",
    "Encounter",
    "PassiveHelm",
    "RunFunction",
    "RunSpec",
    "TurnResponse",
    "avoidability",
    "build_setup",
    "campaign_fingerprint",
    "campaign_from_dict",
    "campaign_to_dict",
    "cell_first_index",
    "cell_values",
    "closed_loop_run",
    "execute_run",
    "layout_order",
    "list_campaigns",
    "load_campaign",
    "n_obstacle_targets",
    "obstacle_tables",
    "parse_run_id",
    "read_results",
    "rich_progress",
    "run_campaign",
    "run_id",
    "run_indices",
    "run_location",
    "run_one",
    "run_spec",
    "safety_summary",
    "scenario_table",
    "shipped_campaign_names",
    "straight_path_clearance_m",
    "summarise",
    "vehicle_turn_response",
    "wilson_interval",
    "write_analysis",
]
