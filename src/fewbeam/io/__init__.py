"""Files: NetCDF4 run logs and ROS 2 bags (needs the ``tools`` extra).

A :class:`RunLog` is the in-memory record of one run. :func:`write_run_log` and
:func:`read_run_log` store it as NetCDF4 (``docs/run-log-format.md``; levels packed in
:data:`LEVEL_STEP_DB` steps, compressed);
:func:`export_bag` and :func:`import_bag` move it to and from ROS 2 bags in sqlite3 or
MCAP storage (``docs/ros2.md``). :func:`fit_trajectory_model` fits the decision's trajectory
model to the manoeuvres a log holds, :func:`trajectory_model_toml` writes it as a
scenario's ``[avoider.trajectories]`` table (``docs/vehicle.md``).
"""

from fewbeam.io._bag_export import (
    COV_DIAG,
    DEFAULT_DECISION_TOPIC,
    DEFAULT_IMAGE_TOPIC,
    DEFAULT_ODOM_TOPIC,
    body_to_sonar,
    export_bag,
    sonar_to_body,
)
from fewbeam.io._bag_import import BagReadError, decode_odometry, import_bag
from fewbeam.io._files import (
    atomic_directory,
    atomic_path,
    default_file_mode,
    write_json_atomic,
    write_text_atomic,
)
from fewbeam.io._geometry_from_bag import match_geometry
from fewbeam.io._netcdf import (
    FORMAT_VERSION,
    LEVEL_LIMIT_DB,
    LEVEL_STEP_DB,
    LevelEncoding,
    read_run_log,
    write_run_log,
)
from fewbeam.io._rosmsgs import CODE_DTYPES, image_samples
from fewbeam.io._runlog import (
    Avoidance,
    Environment,
    Navigation,
    Provenance,
    RawCounts,
    RunLog,
    Truth,
)
from fewbeam.io._runlog_append import RunLogAppender
from fewbeam.io._trajectory_log import (
    fit_trajectory_log,
    fit_trajectory_model,
    trajectory_model_toml,
)

__all__ = [
    "CODE_DTYPES",
    "COV_DIAG",
    "DEFAULT_DECISION_TOPIC",
    "DEFAULT_IMAGE_TOPIC",
    "DEFAULT_ODOM_TOPIC",
    "FORMAT_VERSION",
    "LEVEL_LIMIT_DB",
    "LEVEL_STEP_DB",
    "Avoidance",
    "BagReadError",
    "Environment",
    "LevelEncoding",
    "Navigation",
    "Provenance",
    "RawCounts",
    "RunLog",
    "RunLogAppender",
    "Truth",
    "atomic_directory",
    "atomic_path",
    "body_to_sonar",
    "decode_odometry",
    "default_file_mode",
    "export_bag",
    "fit_trajectory_log",
    "fit_trajectory_model",
    "image_samples",
    "import_bag",
    "match_geometry",
    "read_run_log",
    "sonar_to_body",
    "trajectory_model_toml",
    "write_json_atomic",
    "write_run_log",
    "write_text_atomic",
]
