"""Read a ROS 2 bag (sqlite3 or MCAP, ours or someone else's) into a :class:`RunLog`.

See ``docs/ros2.md`` for topic selection, image layouts, frames, how a geometry is built
from beam directions, and what happens with truncated or corrupt bags.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from fewbeam.errors import FewbeamError, FileFormatError, InputError
from fewbeam.io._bag_export import COV_DIAG, CUSTOM_DATA_KEY, sonar_to_body
from fewbeam.io._geometry_from_bag import geometry_from_directions, match_geometry
from fewbeam.io._mcap_scan import McapChannel, McapMessage, McapScanError, McapSchema, scan_mcap
from fewbeam.io._rosmsgs import (
    DECISION_TYPE,
    IMAGE_TYPE,
    ODOM_TYPE,
    image_samples,
    typestore,
)
from fewbeam.io._runlog import (
    NAV_FIELDS,
    NO_ACTION,
    Avoidance,
    Environment,
    Navigation,
    Provenance,
    RawCounts,
    RunLog,
)
from fewbeam.rotation import euler_zyx_from_matrix, matrix_from_quaternion
from fewbeam.sonar import Beam, SonarGeometry

__all__ = ["BagReadError", "decode_odometry", "import_bag"]

#: The navigation fields an Odometry message carries (all but the altitude), in the order
#: of :data:`~fewbeam.io._runlog.NAV_FIELDS` and of ``decode_odometry``'s values.
_ODOMETRY_FIELDS = tuple(f for f in NAV_FIELDS if f != "altitude_m")

Layout = Literal["range-major", "beam-major"]


class BagReadError(FileFormatError):
    """A bag is truncated or corrupt; ``partial`` holds the run read before the fault.

    ``partial`` is ``None`` when nothing usable (no ping) was read.
    """

    def __init__(
        self, message: str, *, path: str, position: str | None = None, partial: RunLog | None = None
    ) -> None:
        super().__init__(message, path=path, position=position)
        self.partial = partial


@dataclass
class _Conn:
    id: int
    topic: str
    msgtype: str


@dataclass
class _Fault:
    index: int
    last_ns: int | None
    reason: str

    @property
    def position(self) -> str:
        after = "before any message" if self.last_ns is None else f"after stamp {self.last_ns} ns"
        return f"message {self.index} ({after})"


@dataclass
class _Collected:
    ping_ns: list[int] = field(default_factory=list)
    images: list[npt.NDArray[Any]] = field(default_factory=list)
    dirs_sonar: npt.NDArray[np.float64] | None = None
    ranges: npt.NDArray[np.float64] | None = None
    dtype_code: int | None = None
    tx: npt.NDArray[np.float64] | None = None
    rx: npt.NDArray[np.float64] | None = None
    frequency_hz: float = math.nan
    sound_speed_mps: float = math.nan
    nav: list[tuple[int, list[float]]] = field(default_factory=list)
    decisions: list[tuple[int, Any]] = field(default_factory=list)


# ------------------------------------------------------------------------------ sources
@dataclass
class _Source:
    """An open bag: its connections, a reader of chosen connections' messages, custom data.

    ``messages(ids)`` yields ``(connection id, record stamp ns, raw CDR)`` in storage order;
    ``scan_fault`` is where a damaged MCAP file read by the scanner stopped.
    """

    conns: list[_Conn]
    messages: Callable[[list[int]], Iterator[tuple[int, int, bytes]]]
    custom: dict[str, Any]
    scan_fault: McapScanError | None = None
    reader: Any = None

    def close(self) -> None:
        if self.reader is not None:
            self.reader.close()


def _open_source(src: Path) -> _Source:
    """The bag through rosbags, else (a damaged MCAP file) through the tolerant scanner."""
    try:
        return _rosbags_source(src)
    except Exception as exc:  # rosbags raises ReaderError, OSError, sqlite/apsw errors, ...
        mcaps = [f for f in _storage_files(src) if f.suffix == ".mcap"]
        if not mcaps:
            raise FileFormatError(
                f"cannot open the bag: {exc}", path=str(src), position="open"
            ) from None
        return _scan_source(mcaps[0], src)


def _storage_files(path: Path) -> list[Path]:
    if path.is_dir():
        return sorted([*path.glob("*.mcap"), *path.glob("*.db3")])
    return [path]


def _custom_from_yaml(path: Path) -> dict[str, Any]:
    meta = path / "metadata.yaml" if path.is_dir() else path.parent / "metadata.yaml"
    if not meta.is_file():
        return {}
    try:
        from ruamel.yaml import YAML

        doc = YAML(typ="safe").load(meta.read_text())
        custom = doc["rosbag2_bagfile_information"].get("custom_data") or {}
        return dict(custom)
    except Exception:  # a foreign or damaged metadata file gives no custom data
        return {}


def _rosbags_source(path: Path) -> _Source:
    from rosbags.rosbag2 import Reader

    reader = Reader(path)
    try:
        reader.open()
    except BaseException:
        with contextlib.suppress(Exception):
            reader.close()
        raise
    conns = [_Conn(c.id, c.topic, c.msgtype) for c in reader.connections]
    custom = getattr(getattr(reader, "storage", None), "metadata", None)
    custom_data = dict(getattr(custom, "custom", None) or {})
    if not custom_data:
        custom_data = _custom_from_yaml(path)

    def messages(selected: list[int]) -> Iterator[tuple[int, int, bytes]]:
        wanted = [c for c in reader.connections if c.id in selected]
        for conn, ns, raw in reader.messages(connections=wanted):
            yield conn.id, ns, bytes(raw)

    return _Source(conns, messages, custom_data, reader=reader)


def _scan_source(mcap: Path, bag: Path) -> _Source:
    schemas: dict[int, McapSchema] = {}
    channels: dict[int, McapChannel] = {}
    msgs: list[McapMessage] = []
    fault: McapScanError | None = None
    try:
        for rec in scan_mcap(mcap):
            if isinstance(rec, McapSchema):
                schemas[rec.id] = rec
            elif isinstance(rec, McapChannel):
                channels[rec.id] = rec
            else:
                msgs.append(rec)
    except McapScanError as exc:
        fault = exc
    conns = [
        _Conn(c.id, c.topic, schemas[c.schema_id].name if c.schema_id in schemas else "")
        for c in channels.values()
    ]

    def messages(selected: list[int]) -> Iterator[tuple[int, int, bytes]]:
        wanted = set(selected)
        return ((m.channel_id, m.log_time_ns, m.data) for m in msgs if m.channel_id in wanted)

    return _Source(conns, messages, _custom_from_yaml(bag), scan_fault=fault)


# ------------------------------------------------------------------------------ topics
def _choose(
    conns: list[_Conn], msgtype: str, topic: str | None, label: str, path: Path, required: bool
) -> list[int]:
    listing = ", ".join(f"{c.topic} ({c.msgtype})" for c in conns) or "none"
    if topic is not None:
        ids = [c.id for c in conns if c.topic == topic]
        if not ids:
            raise FileFormatError(
                f"no topic {topic!r} for {label}; topics: {listing}", path=str(path)
            )
        bad = {c.msgtype for c in conns if c.topic == topic} - {msgtype}
        if bad:
            raise FileFormatError(
                f"topic {topic!r} carries {', '.join(sorted(bad))}, expected {msgtype}",
                path=str(path),
            )
        return ids
    topics = sorted({c.topic for c in conns if c.msgtype == msgtype})
    if len(topics) > 1:
        raise FileFormatError(
            f"several {msgtype} topics for {label} ({', '.join(topics)}); choose one with "
            f"{label}_topic=; topics: {listing}",
            path=str(path),
        )
    if not topics:
        if required:
            raise FileFormatError(
                f"no {msgtype} topic for {label}; topics: {listing}", path=str(path)
            )
        return []
    return [c.id for c in conns if c.topic == topics[0]]


def _topic_kinds(
    conns: list[_Conn],
    src: Path,
    image_topic: str | None,
    odom_topic: str | None,
    decision_topic: str | None,
) -> dict[int, str]:
    """Message type of each connection to read: the image, odometry and decision topics."""
    img_ids = _choose(conns, IMAGE_TYPE, image_topic, "image", src, required=True)
    odom_ids = _choose(conns, ODOM_TYPE, odom_topic, "odom", src, required=False)
    dec_ids = _choose(conns, DECISION_TYPE, decision_topic, "decision", src, required=False)
    return (
        {i: IMAGE_TYPE for i in img_ids}
        | {i: ODOM_TYPE for i in odom_ids}
        | {i: DECISION_TYPE for i in dec_ids}
    )


# ----------------------------------------------------------------------------- decoding
def _collect(
    source: _Source, kinds: dict[int, str], store: Any, layout: Layout, odom_convention: str
) -> tuple[_Collected, _Fault | None]:
    """Decode the chosen connections' messages in storage order, up to the first fault."""
    col = _Collected()
    fault: _Fault | None = None
    index, last_ns = 0, None
    try:
        for cid, ns, raw in source.messages(list(kinds)):
            try:
                msg = store.deserialize_cdr(raw, kinds[cid])
                _add_message(col, msg, kinds[cid], ns, layout, odom_convention)
            except Exception as exc:
                fault = _Fault(index, last_ns, f"message cannot be decoded: {exc}")
                break
            index, last_ns = index + 1, ns
    except Exception as exc:  # storage fault while iterating (corrupt page, ...)
        fault = _Fault(index, last_ns, f"storage error: {exc}")
    if fault is None and source.scan_fault is not None:
        fault = _Fault(index, last_ns, f"file cut short or damaged: {source.scan_fault}")
    return col, fault


def _add_message(
    col: _Collected, msg: Any, kind: str, ns: int, layout: Layout, odom_convention: str
) -> None:
    """File one decoded message in ``col`` under its header stamp (``ns`` if that is 0)."""
    stamp = _stamp_ns(msg, ns)
    if kind == IMAGE_TYPE:
        _decode_image(msg, col, layout)
        col.ping_ns.append(stamp)
    elif kind == ODOM_TYPE:
        col.nav.append((stamp, decode_odometry(msg, odom_convention)))
    else:
        col.decisions.append((stamp, msg))


def _decode_image(msg: Any, col: _Collected, layout: Layout) -> None:
    dirs = np.array([[v.x, v.y, v.z] for v in msg.beam_directions], dtype=np.float64)
    ranges = np.asarray(msg.ranges, dtype=np.float64)
    img = msg.image
    n_beams, n_bins = dirs.shape[0], ranges.shape[0]
    if n_beams == 0 or n_bins == 0:
        raise ValueError(f"image has {n_beams} beam directions and {n_bins} ranges")
    frame = image_samples(img, n_beams, n_bins, layout)
    if col.dirs_sonar is None:
        col.dirs_sonar, col.ranges, col.dtype_code = dirs, ranges, int(img.dtype)
        info = msg.ping_info
        if len(info.tx_beamwidths) == n_beams and len(info.rx_beamwidths) == n_beams:
            col.tx = np.asarray(info.tx_beamwidths, dtype=np.float64)
            col.rx = np.asarray(info.rx_beamwidths, dtype=np.float64)
        col.frequency_hz = float(info.frequency) or math.nan
        col.sound_speed_mps = float(info.sound_speed) or math.nan
    else:
        assert col.ranges is not None
        if (
            dirs.shape != col.dirs_sonar.shape
            or not np.array_equal(dirs, col.dirs_sonar)
            or not np.array_equal(ranges, col.ranges)
            or int(img.dtype) != col.dtype_code
        ):
            raise ValueError(
                "the sonar layout (beam directions, ranges or dtype) changed "
                "within the bag; import the parts separately"
            )
    col.images.append(np.ascontiguousarray(frame))


def _euler_from_quaternion(q: tuple[float, float, float, float], enu: bool) -> tuple[float, ...]:
    R = matrix_from_quaternion(q)
    if enu:  # world ENU -> NED, body FLU -> FRD
        Pw = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
        Pb = np.diag([1.0, -1.0, -1.0])
        R = Pw @ R @ Pb
    return euler_zyx_from_matrix(R)


def decode_odometry(msg: Any, convention: str) -> list[float]:
    enu = convention == "enu" or (
        convention == "auto"
        and not (
            msg.header.frame_id.lower().endswith("ned")
            or msg.child_frame_id.lower().endswith("frd")
        )
    )
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    pcov, tcov = np.asarray(msg.pose.covariance), np.asarray(msg.twist.covariance)
    if enu:
        pos = [p.y, p.x, -p.z]
        vel = [lin.x, -lin.y, -lin.z]
        rates = [-ang.y, -ang.z]
    else:
        pos = [p.x, p.y, p.z]
        vel = [lin.x, lin.y, lin.z]
        rates = [ang.y, ang.z]
    q = (float(o.x), float(o.y), float(o.z), float(o.w))
    if any(math.isnan(c) for c in q) or sum(c * c for c in q) == 0.0:
        att = [math.nan] * 3
    else:
        att = list(_euler_from_quaternion(q, enu))
    for k in range(3):
        if pcov[COV_DIAG[3 + k]] == -1.0:
            att[k] = math.nan
        if pcov[COV_DIAG[k]] == -1.0:
            pos[k] = math.nan
        if tcov[COV_DIAG[k]] == -1.0:
            vel[k] = math.nan
    for k in range(2):
        if tcov[COV_DIAG[4 + k]] == -1.0:
            rates[k] = math.nan
    # north, east, depth, roll, pitch, heading, speed, sway, heave, yaw_rate, pitch_rate
    return [float(v) for v in (*pos, *att, *vel, rates[1], rates[0])]


# -------------------------------------------------------------------------------- main
def import_bag(
    path: str | os.PathLike[str],
    *,
    image_topic: str | None = None,
    odom_topic: str | None = None,
    decision_topic: str | None = None,
    layout: Layout = "range-major",
    geometry: SonarGeometry | None = None,
    on_error: Literal["raise", "keep"] = "raise",
    odom_convention: Literal["auto", "ned", "enu"] = "auto",
    direction_tol_rad: float = 1e-3,
    time_offset_ns: int | Literal["first"] = 0,
    provenance: Provenance | None = None,
) -> RunLog:
    """Read a ROS 2 bag into a run log.

    Parameters
    ----------
    path
        A bag directory (with ``metadata.yaml``) or a single ``.mcap`` / ``.db3`` file.
    image_topic, odom_topic, decision_topic
        Topics to read; ``None`` picks the one topic of the right type
        (``ProjectedSonarImage``, ``Odometry``, ``AvoidanceDecision``). Odometry and
        decisions are optional; images are required.
    layout
        Order of ``image.data``: ``"range-major"`` (element ``bin * beam_count + beam``,
        fewbeam's and the design's convention) or ``"beam-major"`` (``beam * n_bins + bin``).
        The data length cannot tell them apart, so it is an explicit choice.
    geometry
        Expected geometry: bag beams are matched to its beams by direction (within
        ``direction_tol_rad``) and reordered to its order. Without it, a geometry stored by
        fewbeam in the bag's custom data is used when it matches, else one is built from the
        directions (``docs/ros2.md``).
    on_error
        On a truncated or corrupt bag: ``"raise"`` raises :class:`BagReadError` (its
        ``partial`` holds the run read before the fault); ``"keep"`` returns that run with
        the fault in ``provenance.notes``.
    odom_convention
        Frames of the odometry: ``"ned"`` (world NED, body FRD), ``"enu"`` (REP 103: world
        ENU, body FLU, converted) or ``"auto"`` (NED when the frame id ends in ``ned`` or the
        child frame id in ``frd``).
    direction_tol_rad
        Angle tolerance when matching beam directions.
    time_offset_ns
        Subtracted from every stamp (ns) before it becomes seconds; ``"first"`` subtracts
        the earliest stamp read, so that times from a UNIX-epoch recording keep sub-microsecond
        resolution in float64 seconds.
    provenance
        Provenance of the result; default: the bag's fewbeam custom data, else a new one
        whose source is ``path`` and whose creation time is the first message's stamp.

    Raises
    ------
    FileFormatError
        The bag cannot be opened, topics are missing or ambiguous (the message lists the
        topics), the beams do not match ``geometry`` or cannot be mapped to fans.
    BagReadError
        A truncated or corrupt bag with ``on_error="raise"``; the message names the file and
        the position (message index and the last good stamp).
    """
    if layout not in ("range-major", "beam-major"):
        raise InputError(f"layout must be 'range-major' or 'beam-major', got {layout!r}")
    if on_error not in ("raise", "keep"):
        raise InputError(f"on_error must be 'raise' or 'keep', got {on_error!r}")
    if odom_convention not in ("auto", "ned", "enu"):
        raise InputError(f"odom_convention must be 'auto', 'ned' or 'enu', got {odom_convention!r}")
    src = Path(path)
    if not src.exists():
        raise FileFormatError("no such bag", path=str(src))
    store = typestore()
    source = _open_source(src)
    try:
        kinds = _topic_kinds(source.conns, src, image_topic, odom_topic, decision_topic)
        col, fault = _collect(source, kinds, store, layout, odom_convention)
    finally:
        source.close()

    fb = _fewbeam_custom(source.custom)
    try:
        log = _assemble(col, fb, src, geometry, direction_tol_rad, provenance, time_offset_ns)
    except FileFormatError as exc:
        if fault is not None:
            raise BagReadError(
                f"{fault.reason}; nothing usable was read before it ({exc})",
                path=str(src),
                position=fault.position,
            ) from None
        raise
    if fault is not None:
        note = f"import of {src} stopped at {fault.position}: {fault.reason}"
        log = replace(log, provenance=replace(log.provenance, notes=(*log.provenance.notes, note)))
        if on_error == "raise":
            raise BagReadError(fault.reason, path=str(src), position=fault.position, partial=log)
    return log


def _stamp_ns(msg: Any, fallback: int) -> int:
    st = msg.header.stamp
    ns = int(st.sec) * 1_000_000_000 + int(st.nanosec)
    return ns if ns or not fallback else fallback


def _fewbeam_custom(custom: dict[str, Any]) -> dict[str, Any]:
    text = custom.get(CUSTOM_DATA_KEY)
    if not isinstance(text, str):
        return {}
    try:
        doc = json.loads(text)
    except json.JSONDecodeError:
        return {}
    return doc if isinstance(doc, dict) else {}


def _section(doc: dict[str, Any], key: str) -> dict[str, Any]:
    value = doc.get(key)
    return value if isinstance(value, dict) else {}


def _stored_geometry(fb: dict[str, Any]) -> SonarGeometry | None:
    g = fb.get("geometry")
    if not isinstance(g, dict):
        return None
    try:
        beams = tuple(
            Beam(
                b["name"],
                b["azimuth_rad"],
                b["elevation_rad"],
                b["azimuth_width_rad"],
                b["elevation_width_rad"],
                tuple(b["fans"]),
            )
            for b in g["beams"]
        )
        return SonarGeometry(
            beams, g["n_bins"], g["max_range_m"], g["ping_interval_s"], g["contour_db"]
        )
    except (KeyError, TypeError, FewbeamError):
        return None


def _assemble(
    col: _Collected,
    fb: dict[str, Any],
    src: Path,
    geometry: SonarGeometry | None,
    tol: float,
    provenance: Provenance | None,
    offset_ns: int | str,
) -> RunLog:
    """The run from the collected messages and the bag's fewbeam custom data ``fb``."""
    if not col.images:
        raise FileFormatError("the bag holds no readable sonar image", path=str(src))
    geom, order, notes = _bag_geometry(col, fb, src, geometry, tol)
    stamps = [*col.ping_ns, *(n for n, _ in col.nav), *(n for n, _ in col.decisions)]
    first_ns = min(stamps)
    off = first_ns if offset_ns == "first" else int(offset_ns)
    t_ping, level, counts = _pings(col, order, fb, off)
    navigation = _navigation(col, off)
    avoidance = _avoidance(col, t_ping, fb, geom, off) if col.decisions else None
    environment = _environment(col, fb)
    if provenance is None:
        provenance = _default_provenance(fb, src, first_ns)
    provenance = replace(provenance, notes=(*provenance.notes, *notes))
    return RunLog(
        geom,
        t_ping / 1e9,
        navigation,
        provenance,
        level_db=level,
        counts=counts,
        environment=environment,
        avoidance=avoidance,
    )


def _bag_geometry(
    col: _Collected,
    fb: dict[str, Any],
    src: Path,
    geometry: SonarGeometry | None,
    tol: float,
) -> tuple[SonarGeometry, npt.NDArray[np.int64] | None, list[str]]:
    """The run's geometry, the bag row of each of its beams (``None``: as in the bag), notes.

    ``geometry`` when given (it must match), else the one fewbeam stored in the bag when it
    matches, else one built from the beam directions.
    """
    assert col.dirs_sonar is not None
    assert col.ranges is not None
    dirs_body = sonar_to_body(col.dirs_sonar)
    if geometry is not None:
        return geometry, match_geometry(geometry, dirs_body, col.ranges, tol, src), []
    stored = _stored_geometry(fb)
    if stored is not None:
        with contextlib.suppress(FileFormatError):
            return stored, match_geometry(stored, dirs_body, col.ranges, tol, src), []
    geom, notes = geometry_from_directions(dirs_body, col.ranges, col.rx, col.tx, src)
    return geom, None, notes


def _pings(
    col: _Collected, order: npt.NDArray[np.int64] | None, fb: dict[str, Any], off: int
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.float64] | None, RawCounts | None]:
    """Ping stamps (ns after ``off``) in time order, and the images as levels or counts."""
    stack = np.stack(col.images)  # (n_pings, n_beams_bag, n_bins)
    if order is not None:
        stack = stack[:, order, :]
    t_ping = np.array(col.ping_ns, dtype=np.int64) - off
    sort = np.argsort(t_ping, kind="stable")
    stack, t_ping = stack[sort], t_ping[sort]
    if stack.dtype.kind == "f":
        return t_ping, stack.astype(np.float64), None
    conv = _section(fb, "counts")
    return t_ping, None, RawCounts(stack, **{k: float(v) for k, v in conv.items()})


def _navigation(col: _Collected, off: int) -> Navigation:
    """The odometry in time order, times in seconds after ``off`` ns."""
    nav_sorted = sorted(col.nav, key=lambda x: x[0])
    nav_t = (np.array([n for n, _ in nav_sorted], dtype=np.int64) - off) / 1e9
    n_fields = len(_ODOMETRY_FIELDS)
    cols = np.array([v for _, v in nav_sorted], dtype=np.float64).reshape(len(nav_sorted), n_fields)
    return Navigation(nav_t, **{n: cols[:, k] for k, n in enumerate(_ODOMETRY_FIELDS)})


def _environment(col: _Collected, fb: dict[str, Any]) -> Environment | None:
    """The environment fewbeam stored, else the images' sound speed and frequency if any."""
    envd = fb.get("environment")
    if isinstance(envd, dict):
        return Environment(**{k: (math.nan if v is None else float(v)) for k, v in envd.items()})
    if math.isnan(col.frequency_hz) and math.isnan(col.sound_speed_mps):
        return None
    return Environment(sound_speed_mps=col.sound_speed_mps, frequency_hz=col.frequency_hz)


def _default_provenance(fb: dict[str, Any], src: Path, first_ns: int) -> Provenance:
    """The provenance fewbeam stored, else a new one: source ``src``, created at the first stamp."""
    pd = fb.get("provenance")
    if isinstance(pd, dict):
        return Provenance(
            pd["fewbeam_version"],
            pd["source"],
            pd["created_utc"],
            pd["configuration_json"],
            pd["seed"],
            tuple(pd["notes"]),
        )
    created = datetime.fromtimestamp(first_ns / 1e9, tz=UTC).isoformat()
    return Provenance("", str(src), created)


def _avoidance(
    col: _Collected,
    t_ping: npt.NDArray[np.int64],
    fb: dict[str, Any],
    geom: SonarGeometry,
    off: int,
) -> Avoidance:
    names: list[str] = []
    avd = _section(fb, "avoidance")
    for n in avd.get("action_names", []):
        names.append(str(n))
    for _, msg in col.decisions:
        for n in msg.action_names:
            if n not in names:
                names.append(str(n))
    n_p, n_a = t_ping.size, len(names)
    action = [NO_ACTION] * n_p
    best = [NO_ACTION] * n_p
    takeover = np.zeros(n_p, dtype=bool)
    p = np.full((n_p, n_a), np.nan)
    loss = np.full((n_p, n_a), np.nan)
    health = np.zeros(n_p, dtype=np.uint32)
    half = 0.5 * geom.ping_interval_s * 1e9
    for raw_ns, msg in col.decisions:
        ns = raw_ns - off
        k = int(np.searchsorted(t_ping, ns))
        cands = [j for j in (k - 1, k) if 0 <= j < n_p]
        if not cands:
            continue
        j = min(cands, key=lambda c: abs(int(t_ping[c]) - ns))
        if abs(int(t_ping[j]) - ns) > half:
            continue
        action[j], best[j] = str(msg.action), str(getattr(msg, "best_action", ""))
        takeover[j] = bool(msg.takeover)
        cols = [names.index(str(n)) for n in msg.action_names]
        p[j, cols] = np.asarray(msg.collision_probability, dtype=np.float64)
        loss[j, cols] = np.asarray(msg.expected_loss, dtype=np.float64)
        health[j] = int(msg.health)
    flags = tuple(str(f) for f in avd.get("health_flag_names", []))
    high = int(np.bitwise_or.reduce(health, initial=0)).bit_length()
    if high > len(flags):
        flags = (*flags, *(f"bit{i}" for i in range(len(flags), high)))
    return Avoidance(
        tuple(names),
        tuple(action),
        takeover,
        tuple(best),
        p,
        loss,
        health,
        flags,
        str(avd.get("settings_json", "{}")),
    )
