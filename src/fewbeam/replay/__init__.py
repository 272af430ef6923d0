"""Replay a recorded run through the avoider with other settings (needs the ``tools`` extra).

The paper's post-processing, as a tool: :func:`replay_log` re-runs the avoider open loop on
a :class:`fewbeam.io.RunLog`'s pings and navigation once per :class:`ReplaySetting`
(a sensitivity and avoider overrides) and returns each setting's decisions and metrics;
:func:`replay` reads a run log or a ROS 2 bag and writes ``summary.json`` and figures;
:func:`replay_command` is what ``fewbeam replay`` calls. The figures of a
:class:`ReplayResult` are :func:`plot_replay_paths`, :func:`plot_replay_echogram`,
:func:`plot_replay_maps` and :func:`plot_replay_detection`; :func:`replay_figures` writes
them all. See ``docs/replay.md``.
"""

from fewbeam.replay._command import (
    DEFAULT_SENSITIVITIES_DB,
    PAPER_SNAPSHOT,
    load_recording,
    paper_comparison,
    replay,
    replay_command,
    replay_summary,
)
from fewbeam.replay._core import (
    DEFAULT_SNAPSHOT_RANGE_M,
    ReplayResult,
    SettingResult,
    TruthView,
    planner_waypoints,
    replay_log,
    truth_view,
)
from fewbeam.replay._figures import (
    plot_replay_detection,
    plot_replay_echogram,
    plot_replay_maps,
    plot_replay_paths,
    replay_figures,
)
from fewbeam.replay._metrics import decision_metrics, in_corridor_ned
from fewbeam.replay._settings import (
    METHODS,
    Method,
    ReplaySetting,
    avoider_config,
    config_from_settings_json,
    parse_sets,
)

__all__ = [
    "DEFAULT_SENSITIVITIES_DB",
    "DEFAULT_SNAPSHOT_RANGE_M",
    "METHODS",
    "PAPER_SNAPSHOT",
    "Method",
    "ReplayResult",
    "ReplaySetting",
    "SettingResult",
    "TruthView",
    "avoider_config",
    "config_from_settings_json",
    "decision_metrics",
    "in_corridor_ned",
    "load_recording",
    "paper_comparison",
    "parse_sets",
    "planner_waypoints",
    "plot_replay_detection",
    "plot_replay_echogram",
    "plot_replay_maps",
    "plot_replay_paths",
    "replay",
    "replay_command",
    "replay_figures",
    "replay_log",
    "replay_summary",
    "truth_view",
]
