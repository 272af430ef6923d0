"""Write a :class:`RunLog` to a ROS 2 bag (sqlite3 or MCAP storage) with rosbags.

Frames (see ``docs/ros2.md``): the sonar frame has Z forward, X up and Y starboard
(right-handed), so a body-frame vector ``(x, y, z)`` (x fwd, y stbd, z down) is
``(X, Y, Z) = (-z, y, x)`` in the sonar frame; this is a proper rotation (determinant +1).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from fewbeam.errors import FileFormatError, InputError
from fewbeam.io._files import atomic_directory
from fewbeam.io._rosmsgs import DECISION_TYPE, DTYPE_CODES, IMAGE_TYPE, ODOM_TYPE, typestore
from fewbeam.io._runlog import RunLog
from fewbeam.rotation import quaternion_from_euler_zyx

__all__ = [
    "CUSTOM_DATA_KEY",
    "DEFAULT_DECISION_TOPIC",
    "DEFAULT_IMAGE_TOPIC",
    "DEFAULT_ODOM_TOPIC",
    "body_to_sonar",
    "export_bag",
    "sonar_to_body",
]

DEFAULT_IMAGE_TOPIC = "/fewbeam/sonar/image"
DEFAULT_ODOM_TOPIC = "/fewbeam/nav/odom"
DEFAULT_DECISION_TOPIC = "/fewbeam/avoidance/decision"
#: Key of the rosbag2 ``custom_data`` entry holding what the messages cannot carry.
CUSTOM_DATA_KEY = "fewbeam.run_log"

#: Pose / twist covariance diagonal indices, in the order x, y, z, rot x, rot y, rot z.
COV_DIAG = (0, 7, 14, 21, 28, 35)


def body_to_sonar(v_body: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Body-frame vectors ``(..., 3)`` (x fwd, y stbd, z down) in the sonar frame (X up, Z fwd).

    Examples
    --------
    >>> body_to_sonar([1.0, 0.0, 0.0]).tolist()   # forward is +Z
    [-0.0, 0.0, 1.0]
    >>> body_to_sonar([0.0, 0.0, -1.0]).tolist()  # up is +X
    [1.0, 0.0, 0.0]
    """
    v = np.asarray(v_body, dtype=np.float64)
    return np.stack([-v[..., 2], v[..., 1], v[..., 0]], axis=-1)


def sonar_to_body(v_sonar: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Inverse of :func:`body_to_sonar`: ``(x, y, z) = (Z, Y, -X)``."""
    v = np.asarray(v_sonar, dtype=np.float64)
    return np.stack([v[..., 2], v[..., 1], -v[..., 0]], axis=-1)


def stamp_ns(t_s: float, offset_ns: int) -> int:
    """Nanoseconds of a time in seconds, rounded to the nearest nanosecond, plus an offset."""
    return round(float(t_s) * 1e9) + offset_ns


def _header(store: Any, ns: int, frame: str) -> Any:
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    sec, nanosec = divmod(ns, 1_000_000_000)
    if not -(2**31) <= sec < 2**31:
        raise InputError(f"time stamp {ns} ns does not fit a ROS 2 Time (int32 seconds)")
    return Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=frame)


def _custom_data(log: RunLog, image_kind: str) -> str:
    g = log.geometry
    av = log.avoidance
    env = log.environment
    p = log.provenance
    doc: dict[str, Any] = {
        "format": "fewbeam bag custom data 1.0",
        "image": image_kind,
        "geometry": {
            "beams": [
                {
                    "name": b.name,
                    "azimuth_rad": b.azimuth_rad,
                    "elevation_rad": b.elevation_rad,
                    "azimuth_width_rad": b.azimuth_width_rad,
                    "elevation_width_rad": b.elevation_width_rad,
                    "fans": list(b.fans),
                }
                for b in g.beams
            ],
            "n_bins": g.n_bins,
            "max_range_m": g.max_range_m,
            "ping_interval_s": g.ping_interval_s,
            "contour_db": g.contour_db,
        },
        "provenance": {
            "fewbeam_version": p.fewbeam_version,
            "source": p.source,
            "created_utc": p.created_utc,
            "configuration_json": p.configuration_json,
            "seed": p.seed,
            "notes": list(p.notes),
        },
    }
    if env is not None:
        doc["environment"] = {k: (None if math.isnan(v) else v) for k, v in vars(env).items()}
    if av is not None:
        doc["avoidance"] = {
            "action_names": list(av.action_names),
            "health_flag_names": list(av.health_flag_names),
            "settings_json": av.settings_json,
        }
    if log.counts is not None and image_kind == "counts":
        c = log.counts
        doc["counts"] = {
            k: getattr(c, k)
            for k in (
                "scale_db_per_count",
                "offset_db",
                "tvg_spreading_db",
                "tvg_absorption_db_per_m",
            )
        }
    return json.dumps(doc)


def export_bag(
    log: RunLog,
    out_path: str | os.PathLike[str],
    storage: Literal["sqlite3", "mcap"] = "sqlite3",
    *,
    image: Literal["auto", "level_db", "counts"] = "auto",
    image_topic: str = DEFAULT_IMAGE_TOPIC,
    odom_topic: str = DEFAULT_ODOM_TOPIC,
    decision_topic: str = DEFAULT_DECISION_TOPIC,
    sonar_frame: str = "fewbeam_sonar",
    world_frame: str = "map_ned",
    body_frame: str = "base_link_frd",
    time_offset_ns: int = 0,
) -> Path:
    """Write a run to a ROS 2 bag directory.

    Pings become ``marine_acoustic_msgs/msg/ProjectedSonarImage`` (beam unit vectors in
    the sonar frame, ``ranges`` the bin centres, image range-major: element
    ``bin * beam_count + beam``, float32 dB or the raw counts), navigation becomes
    ``nav_msgs/msg/Odometry`` and decisions ``fewbeam_msgs/msg/AvoidanceDecision``, whose
    .msg text is stored in the bag with the connection. The bag's ``custom_data`` entry
    ``fewbeam.run_log`` (JSON) keeps the geometry, provenance, environment and avoidance
    settings. Truth is not exported. The bag is written under a temporary name beside
    ``out_path`` and moved into place when complete.

    Parameters
    ----------
    log
        The run.
    out_path
        The bag directory to create; it must not exist.
    storage
        ``"sqlite3"`` (``.db3``) or ``"mcap"``.
    image
        ``"level_db"`` (float32 dB), ``"counts"`` (the raw counts in their own dtype) or
        ``"auto"`` (counts when the log has them, else dB).
    image_topic, odom_topic, decision_topic
        Topic names.
    sonar_frame, world_frame, body_frame
        ``frame_id`` of the images; of the odometry (child: ``body_frame``) and decisions.
    time_offset_ns
        Added to every stamp (e.g. a UNIX epoch for a simulated run starting at 0 s).

    Returns
    -------
    Path
        The bag directory.

    Raises
    ------
    InputError
        Unknown storage or image kind, a counts image asked of a log without counts, or
        equal topic names.
    FileFormatError
        ``out_path`` exists, or the bag cannot be written.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    if storage not in ("sqlite3", "mcap"):
        raise InputError(f"storage must be 'sqlite3' or 'mcap', got {storage!r}")
    if image not in ("auto", "level_db", "counts"):
        raise InputError(f"image must be 'auto', 'level_db' or 'counts', got {image!r}")
    kind = ("counts" if log.counts is not None else "level_db") if image == "auto" else image
    if kind == "counts" and log.counts is None:
        raise InputError("image='counts' needs a log with raw counts")
    if kind == "level_db" and log.level_db is None:
        raise InputError("image='level_db' needs a log with level_db")
    topics = [image_topic, odom_topic, decision_topic]
    if len(set(topics)) != 3:
        raise InputError(f"topic names must differ, got {topics}")
    dest = Path(out_path)
    if dest.exists():
        raise FileFormatError("the bag exists already; not overwriting", path=str(dest))
    first = min([float(log.ping_time_s[0])] if log.n_pings else [], default=0.0)
    if log.navigation.n_nav:
        first = min(first, float(log.navigation.t_s[0]))
    if stamp_ns(first, time_offset_ns) < 0:
        raise InputError(
            f"bag time stamps must not be negative: the run starts at {first} s; "
            "pass time_offset_ns to shift it"
        )
    store = typestore()
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    try:
        with atomic_directory(dest) as work:
            writer = Writer(work, version=9, storage_plugin=plugin)
            writer.set_custom_data(CUSTOM_DATA_KEY, _custom_data(log, kind))
            with writer:
                _write_all(
                    writer,
                    store,
                    log,
                    kind,
                    topics,
                    (sonar_frame, world_frame, body_frame),
                    time_offset_ns,
                )
    except (OSError, ValueError, RuntimeError) as exc:
        if isinstance(exc, InputError):
            raise
        raise FileFormatError(f"cannot write bag: {exc}", path=str(dest)) from exc
    return dest


def _write_all(
    writer: Any,
    store: Any,
    log: RunLog,
    kind: str,
    topics: list[str],
    frames: tuple[str, str, str],
    offset_ns: int,
) -> None:
    sonar_frame, world_frame, body_frame = frames
    conn_img = writer.add_connection(topics[0], IMAGE_TYPE, typestore=store)
    conn_odom = writer.add_connection(topics[1], ODOM_TYPE, typestore=store)
    conn_dec = (
        writer.add_connection(topics[2], DECISION_TYPE, typestore=store)
        if log.avoidance is not None
        else None
    )
    T = store.types
    g = log.geometry
    dirs = body_to_sonar(g.beam_unit_vectors_body)
    Vector3 = T["geometry_msgs/msg/Vector3"]
    beam_dirs = [Vector3(x=float(d[0]), y=float(d[1]), z=float(d[2])) for d in dirs]
    env = log.environment
    ping_info = T["marine_acoustic_msgs/msg/PingInfo"](
        frequency=0.0 if env is None or math.isnan(env.frequency_hz) else env.frequency_hz,
        sound_speed=0.0 if env is None or math.isnan(env.sound_speed_mps) else env.sound_speed_mps,
        tx_beamwidths=np.array([b.elevation_width_rad for b in g.beams], dtype=np.float32),
        rx_beamwidths=np.array([b.azimuth_width_rad for b in g.beams], dtype=np.float32),
    )
    ranges = np.asarray(g.bin_centres_m, dtype=np.float32)
    if kind == "counts":
        assert log.counts is not None
        data = log.counts.counts
    else:
        assert log.level_db is not None
        data = log.level_db.astype(np.float32)
    le = data.dtype.newbyteorder("<")
    code = DTYPE_CODES[np.dtype(data.dtype.type)]
    ImageData = T["marine_acoustic_msgs/msg/SonarImageData"]
    Image = T[IMAGE_TYPE]
    for i, t in enumerate(log.ping_time_s):
        ns = stamp_ns(t, offset_ns)
        frame = np.ascontiguousarray(data[i].T, dtype=le)  # (n_bins, n_beams): range-major
        msg = Image(
            header=_header(store, ns, sonar_frame),
            ping_info=ping_info,
            beam_directions=beam_dirs,
            ranges=ranges,
            image=ImageData(
                is_bigendian=False,
                dtype=code,
                beam_count=g.n_beams,
                data=np.frombuffer(frame.tobytes(), dtype=np.uint8),
            ),
        )
        writer.write(conn_img, ns, store.serialize_cdr(msg, IMAGE_TYPE))
    _write_odometry(writer, conn_odom, store, log, world_frame, body_frame, offset_ns)
    if conn_dec is not None:
        av = log.avoidance
        assert av is not None
        Decision = T[DECISION_TYPE]
        for i, t in enumerate(log.ping_time_s):
            ns = stamp_ns(t, offset_ns)
            msg = Decision(
                header=_header(store, ns, body_frame),
                action=av.action[i],
                best_action=av.best_action[i],
                takeover=bool(av.takeover[i]),
                action_names=list(av.action_names),
                collision_probability=np.array(av.collision_probability[i]),
                expected_loss=np.array(av.expected_loss[i]),
                health=int(av.health[i]),
            )
            writer.write(conn_dec, ns, store.serialize_cdr(msg, DECISION_TYPE))


def _write_odometry(
    writer: Any,
    conn: Any,
    store: Any,
    log: RunLog,
    world_frame: str,
    body_frame: str,
    offset_ns: int,
) -> None:
    T = store.types
    nav = log.navigation
    Odometry = T[ODOM_TYPE]
    PoseWithCov = T["geometry_msgs/msg/PoseWithCovariance"]
    TwistWithCov = T["geometry_msgs/msg/TwistWithCovariance"]
    Pose, Twist = T["geometry_msgs/msg/Pose"], T["geometry_msgs/msg/Twist"]
    Point, Quat = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"]
    Vector3 = T["geometry_msgs/msg/Vector3"]
    for i, t in enumerate(nav.t_s):
        ns = stamp_ns(t, offset_ns)
        pos = [float(nav.column(f)[i]) for f in ("north_m", "east_m", "depth_m")]
        att = [float(nav.column(f)[i]) for f in ("roll_rad", "pitch_rad", "heading_rad")]
        lin = [float(nav.column(f)[i]) for f in ("speed_mps", "sway_mps", "heave_mps")]
        ang = [math.nan, float(nav.pitch_rate_rps[i]), float(nav.yaw_rate_rps[i])]  # type: ignore[index]
        pose_cov = np.zeros(36)
        twist_cov = np.zeros(36)
        for k, v in enumerate(pos + att):
            if math.isnan(v):
                pose_cov[COV_DIAG[k]] = -1.0
        for k, v in enumerate(lin + ang):
            if math.isnan(v):
                twist_cov[COV_DIAG[k]] = -1.0
        if all(math.isnan(a) for a in att):
            q = (math.nan,) * 4
        else:
            q = quaternion_from_euler_zyx(*(0.0 if math.isnan(a) else a for a in att))
        msg = Odometry(
            header=_header(store, ns, world_frame),
            child_frame_id=body_frame,
            pose=PoseWithCov(
                pose=Pose(
                    position=Point(x=pos[0], y=pos[1], z=pos[2]),
                    orientation=Quat(x=q[0], y=q[1], z=q[2], w=q[3]),
                ),
                covariance=pose_cov,
            ),
            twist=TwistWithCov(
                twist=Twist(
                    linear=Vector3(x=lin[0], y=lin[1], z=lin[2]),
                    angular=Vector3(x=ang[0], y=ang[1], z=ang[2]),
                ),
                covariance=twist_cov,
            ),
        )
        writer.write(conn, ns, store.serialize_cdr(msg, ODOM_TYPE))
