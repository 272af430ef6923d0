"""``fewbeam live``: the avoider on a vehicle (needs the ``tools`` and ``live`` extras).

Sources turn a sonar's pings and a vehicle's navigation into time-stamped events
(:class:`Source`); the loop runs the avoider on them with deadlines and a safe command;
sinks publish its decisions, set-points and health (:class:`Sink`). Every ping and
decision is appended to a run log that ``fewbeam replay`` reads unchanged. See
``docs/live.md``. The ROS 2 transport's pieces (they need cyclonedds) are in
:mod:`fewbeam.live.ros2`.

:func:`emulate_fan` (``fewbeam emulate``) is imported on first use: it needs brping, which
the rest of the package does not.
"""

from typing import TYPE_CHECKING, Any

from fewbeam.live._command import live_command, run_directory
from fewbeam.live._config import (
    LiveConfig,
    Ros2SinkConfig,
    Ros2SonarConfig,
    build_live_geometry,
    live_config_from_dict,
    load_live_config,
)
from fewbeam.live._loop import LiveSummary, live_avoider_config, run_live
from fewbeam.live._types import (
    Event,
    InputFault,
    LiveContext,
    LiveFlag,
    LiveOutput,
    NavIn,
    PingIn,
    Sink,
    Source,
)

if TYPE_CHECKING:
    from fewbeam.live._emulator import emulate_fan

__all__ = [
    "Event",
    "InputFault",
    "LiveConfig",
    "LiveContext",
    "LiveFlag",
    "LiveOutput",
    "LiveSummary",
    "NavIn",
    "PingIn",
    "Ros2SinkConfig",
    "Ros2SonarConfig",
    "Sink",
    "Source",
    "build_live_geometry",
    "emulate_fan",
    "live_avoider_config",
    "live_command",
    "live_config_from_dict",
    "load_live_config",
    "run_directory",
    "run_live",
]


def __getattr__(name: str) -> Any:
    """The names imported on first use (PEP 562)."""
    if name == "emulate_fan":
        from fewbeam.live._emulator import emulate_fan

        return emulate_fan
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
