"""Files: NetCDF4 run logs and ROS 2 bags (needs the ``tools`` extra).

A :class:`RunLog` is the in-memory record of one run. :func:`write_run_log` and
:func:`read_run_log` store it as NetCDF4 (``docs/run-log-format.md``);
:func:`export_bag` and :func:`import_bag` move it to and from ROS 2 bags in sqlite3 or
MCAP storage (``docs/ros2.md``).
"""

from fewbeam.io._bag_export import (
    DEFAULT_DECISION_TOPIC,
    DEFAULT_IMAGE_TOPIC,
    DEFAULT_ODOM_TOPIC,
    body_to_sonar,
    export_bag,
    sonar_to_body,
)
from fewbeam.io._bag_import import BagReadError, import_bag
from fewbeam.io._netcdf import FORMAT_VERSION, read_run_log, write_run_log
from fewbeam.io._runlog import (
    Avoidance,
    Environment,
    Navigation,
    Provenance,
    RawCounts,
    RunLog,
    Truth,
)

__all__ = [
    "DEFAULT_DECISION_TOPIC",
    "DEFAULT_IMAGE_TOPIC",
    "DEFAULT_ODOM_TOPIC",
    "FORMAT_VERSION",
    "Avoidance",
    "BagReadError",
    "Environment",
    "Navigation",
    "Provenance",
    "RawCounts",
    "RunLog",
    "Truth",
    "body_to_sonar",
    "export_bag",
    "import_bag",
    "read_run_log",
    "sonar_to_body",
    "write_run_log",
]
