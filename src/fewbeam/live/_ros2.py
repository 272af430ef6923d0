"""ROS 2 in and out of ``fewbeam live``, over DDS with ``cyclonedds`` (no ROS installation).

- :class:`Ros2SonarSource`: ``marine_acoustic_msgs/ProjectedSonarImage`` → :class:`PingIn`
  in the geometry's beam order (beams matched by direction, as the bag import matches them).
- :class:`Ros2NavSource`: ``nav_msgs/Odometry`` → :class:`NavIn` (REP 103 ENU/FLU converted
  to NED/FRD as the bag import does).
- :class:`Ros2Sink`: ``<namespace>/decision`` (``fewbeam_msgs/AvoidanceDecision``),
  ``<namespace>/in_control`` (``std_msgs/Bool``), the set-points
  ``<namespace>/setpoint/{heading,depth,speed}`` (``std_msgs/Float64``; rad clockwise from
  north, m positive down, m/s) while fewbeam is in control, and the health as
  ``diagnostic_msgs/DiagnosticArray`` on ``/diagnostics``.

How the DDS side is set up (names, XCDR1, QoS, loopback discovery) is in
:mod:`fewbeam.live._ros2_dds`; the message types in :mod:`fewbeam.live._ros2_types`.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from fewbeam.errors import FewbeamError
from fewbeam.health import Health, HealthFlag
from fewbeam.io import COV_DIAG, decode_odometry, image_samples, match_geometry, sonar_to_body
from fewbeam.live import _ros2_types as msgs
from fewbeam.live._config import CalibrationConfig, Ros2NavConfig, Ros2SinkConfig, Ros2SonarConfig
from fewbeam.live._ros2_dds import DomainLease, dds_topic_name, reader_qos, writer_qos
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
from fewbeam.navigation import NavState
from fewbeam.sonar import SonarGeometry

__all__ = [
    "Ros2NavSource",
    "Ros2Sink",
    "Ros2SonarSource",
    "nav_from_odometry",
    "ping_from_image",
]

FloatArray = npt.NDArray[np.float64]

#: Samples taken from a reader per data-available callback at most (a burst is bounded).
_MAX_TAKE = 256
#: ``diagnostic_msgs/DiagnosticStatus`` levels.
DIAG_OK, DIAG_WARN, DIAG_ERROR = 0, 1, 2


def _stamp_s(header: msgs.Header) -> float:
    """UNIX time (s) of a header stamp; the arrival time when the stamp is zero (unset)."""
    st = header.stamp
    if st.sec == 0 and st.nanosec == 0:
        return time.time()
    return float(st.sec) + float(st.nanosec) * 1e-9


def _header(unix_s: float, frame_id: str) -> msgs.Header:
    ns = round(unix_s * 1e9)
    sec, nanosec = divmod(ns, 1_000_000_000)
    sec = max(-(2**31), min(2**31 - 1, sec))
    return msgs.Header(msgs.Time(int(sec), int(nanosec)), frame_id)


# ------------------------------------------------------------------------------ pings
class _BeamOrder:
    """The geometry's beam order of a message layout, cached while the layout stays."""

    def __init__(self, geometry: SonarGeometry, tol_rad: float, where: str) -> None:
        self.geometry = geometry
        self.tol_rad = tol_rad
        self.where = where
        self._key: tuple[bytes, bytes] | None = None
        self._order: npt.NDArray[np.int64] | None = None

    def __call__(self, dirs_sonar: FloatArray, ranges_m: FloatArray) -> npt.NDArray[np.int64]:
        key = (dirs_sonar.tobytes(), ranges_m.tobytes())
        if key != self._key or self._order is None:
            try:
                order = match_geometry(
                    self.geometry,
                    sonar_to_body(dirs_sonar),
                    ranges_m,
                    self.tol_rad,
                    Path(self.where),
                )
            except FewbeamError as exc:
                raise ValueError(str(exc)) from None
            self._key, self._order = key, order
        return self._order


def _levels_from_counts(
    counts: FloatArray, ranges_m: FloatArray, cal: CalibrationConfig
) -> FloatArray:
    """Integer samples → dB with ``[sonar.calibration]`` (``gain_db`` unused: no gain index)."""
    level = cal.db_per_count * counts + cal.offset_db
    if cal.tvg != "none":
        r = np.maximum(ranges_m, 1e-3)
        k = 20.0 if cal.tvg == "20log" else 40.0
        level = level - (k * np.log10(r) + 2.0 * cal.absorption_db_per_km * r / 1000.0)
    out: FloatArray = np.asarray(level, dtype=np.float64)
    return out


def ping_from_image(
    msg: msgs.ProjectedSonarImage,
    order: Callable[[FloatArray, FloatArray], npt.NDArray[np.int64]],
    layout: str,
    calibration: CalibrationConfig,
) -> tuple[float, FloatArray]:
    """UNIX time (s) and levels ``(n_beams, n_bins)`` dB of a ProjectedSonarImage.

    Parameters
    ----------
    msg
        The message.
    order
        Maps the beam directions (sonar frame) and ranges to the geometry's beam order
        (raises ``ValueError`` when they do not match it).
    layout
        ``"range-major"`` or ``"beam-major"`` order of ``image.data``.
    calibration
        Applied to integer samples; float samples are taken as dB.

    Raises
    ------
    ValueError
        No beams or ranges, NaN or zero beam directions, NaN ranges, a ``beam_count`` that
        differs from the directions, an unknown dtype code, data of the wrong length, or a
        layout that does not match the geometry (beam count, bins, directions).
    """
    dirs = np.array([[v.x, v.y, v.z] for v in msg.beam_directions], dtype=np.float64)
    dirs = dirs.reshape(-1, 3)
    ranges = np.asarray(msg.ranges, dtype=np.float64)
    n_beams, n_bins = dirs.shape[0], ranges.shape[0]
    if n_beams == 0 or n_bins == 0:
        raise ValueError(f"image has {n_beams} beam directions and {n_bins} ranges")
    if not np.all(np.isfinite(dirs)) or np.any(np.linalg.norm(dirs, axis=1) == 0.0):
        raise ValueError("a beam direction is NaN, infinite or zero")
    if not np.all(np.isfinite(ranges)):
        raise ValueError("a range is NaN or infinite")
    samples = image_samples(msg.image, n_beams, n_bins, layout)
    rows = order(dirs, ranges)
    frame = samples[rows, :].astype(np.float64)
    if samples.dtype.kind != "f":
        frame = _levels_from_counts(frame, ranges, calibration)
    return _stamp_s(msg.header), np.ascontiguousarray(frame)


# ---------------------------------------------------------------------------- odometry
def _none_if_nan(v: float) -> float | None:
    """``None`` for NaN (unknown), else the value (an infinite one is rejected downstream)."""
    return None if math.isnan(v) else v


def nav_from_odometry(
    msg: msgs.Odometry, convention: str, run_time: Callable[[float], float]
) -> NavIn:
    """A NavIn of an Odometry message (frames as :func:`fewbeam.io.import_bag` reads them).

    A twist covariance diagonal entry > 0 becomes the matching one-sigma spread
    (``speed_std_mps`` from linear x, ... ``yaw_rate_std_rps`` from angular z); -1 marks the
    value unknown (REP 145 style, as the bag export writes).

    Raises
    ------
    ValueError
        The values do not make a :class:`fewbeam.navigation.NavState` (not finite).
    """
    v = decode_odometry(msg, convention)
    north, east, depth, roll, pitch, heading, speed, sway, heave, yaw_rate, pitch_rate = v
    tcov = np.asarray(msg.twist.covariance, dtype=np.float64)

    def std(k: int) -> float | None:
        c = float(tcov[COV_DIAG[k]])
        return math.sqrt(c) if c > 0.0 and math.isfinite(c) else None

    for label, x in (("position x/y", north), ("position x/y", east), ("roll", roll)):
        if math.isinf(x):
            raise ValueError(f"odometry {label} is infinite")
    t_s = run_time(_stamp_s(msg.header))
    try:
        nav = NavState(
            t_s=t_s,
            speed_mps=_none_if_nan(speed),
            sway_mps=_none_if_nan(sway),
            heave_mps=_none_if_nan(heave),
            yaw_rate_rps=_none_if_nan(yaw_rate),
            pitch_rate_rps=_none_if_nan(pitch_rate),
            heading_rad=_none_if_nan(heading),
            pitch_rad=_none_if_nan(pitch),
            depth_m=_none_if_nan(depth),
            speed_std_mps=std(0),
            sway_std_mps=std(1),
            heave_std_mps=std(2),
            yaw_rate_std_rps=std(5),
            pitch_rate_std_rps=std(4),
        )
    except FewbeamError as exc:
        raise ValueError(str(exc)) from None
    return NavIn(
        nav=nav,
        north_m=_none_if_nan(north),
        east_m=_none_if_nan(east),
        roll_rad=_none_if_nan(roll),
    )


# ----------------------------------------------------------------------------- sources
class _Subscriber:
    """One topic read on CycloneDDS's listener thread; every sample handed to ``on_sample``."""

    def __init__(
        self,
        name: str,
        domain_id: int,
        host: str,
        topic: str,
        msg_type: type[Any],
        on_sample: Callable[[Any, float], Event],
    ) -> None:
        self.name = name
        self.domain_id = domain_id
        self.host = host
        self.topic = topic
        self.msg_type = msg_type
        self.on_sample = on_sample
        self._lease: DomainLease | None = None
        self._emit: Callable[[Event], None] | None = None
        self._lock = threading.Lock()
        self._listener: Any = None
        self._reader: Any = None

    def start(self, emit: Callable[[Event], None]) -> None:
        from cyclonedds.core import Listener
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        with self._lock:
            if self._lease is not None:
                return
            self._emit = emit
            lease = DomainLease(self.domain_id, self.host, self.name)
            try:
                assert lease.participant is not None
                topic = Topic(lease.participant, dds_topic_name(self.topic), self.msg_type)
                # cyclonedds deletes an entity with its Python object: keep them.
                self._listener = Listener(on_data_available=self._on_data)  # type: ignore[no-untyped-call]
                self._reader = DataReader(
                    lease.participant, topic, qos=reader_qos(), listener=self._listener
                )
            except BaseException:
                lease.release()
                raise
            self._lease = lease

    def _on_data(self, reader: Any) -> None:
        """CycloneDDS's listener callback: nothing may escape into its thread."""
        emit = self._emit
        if emit is None:
            return
        try:
            self._take_all(reader, emit)
        except Exception as exc:  # emit itself failed: report it if it still can
            with contextlib.suppress(Exception):
                emit(InputFault(self.name, f"{self.topic}: {exc}", time.monotonic()))

    def _take_all(self, reader: Any, emit: Callable[[Event], None]) -> None:
        for _ in range(_MAX_TAKE):
            try:
                got = reader.take(1)
            except Exception as exc:  # a sample that does not deserialise (truncated, ...)
                emit(
                    InputFault(
                        self.name,
                        f"{self.topic}: message cannot be decoded as "
                        f"{msgs.ros_type_name(self.msg_type.__idl_typename__)}: {exc}",
                        time.monotonic(),
                    )
                )
                continue
            if not got:
                return
            sample = got[0]
            if not isinstance(sample, self.msg_type):  # a dispose/unregister notice
                continue
            received = time.monotonic()
            try:
                event = self.on_sample(sample, received)
            except Exception as exc:
                event = InputFault(self.name, f"{self.topic}: {exc}", received)
            emit(event)

    def stop(self) -> None:
        with self._lock:
            lease, self._lease = self._lease, None
            self._emit = None
        if lease is not None:
            lease.release()  # deletes the reader (and waits for a running callback)
        self._reader = self._listener = None


class Ros2SonarSource(Source):
    """Pings from ``marine_acoustic_msgs/ProjectedSonarImage`` on a ROS 2 topic.

    The message's beams are matched to the geometry's beams by direction (within
    ``direction_tol_deg``, in the sonar frame Z forward, X up, as ``docs/ros2.md`` states)
    and reordered to its order; its ranges must be the geometry's bin centres (within a
    hundredth of a bin). Float images are dB; integer images are counts converted with
    ``[sonar.calibration]``. The header stamp is the ping's time. A message that does not
    fit becomes an :class:`InputFault` naming what was wrong; NaN samples are passed on as
    missing (the avoider flags ``LEVELS_MISSING``).

    Parameters
    ----------
    cfg
        The ``[sonar]`` table (``driver = "ros2"``).
    geometry
        The geometry built from its ``[[sonar.beams]]``.
    """

    def __init__(self, cfg: Ros2SonarConfig, geometry: SonarGeometry) -> None:
        self.cfg = cfg
        self.geometry = geometry
        self.name = f"ros2 sonar {cfg.topic}"
        self._order = _BeamOrder(geometry, math.radians(cfg.direction_tol_deg), cfg.topic)
        self._context: LiveContext | None = None
        self._sub = _Subscriber(
            self.name, cfg.domain_id, cfg.host, cfg.topic, msgs.ProjectedSonarImage, self._convert
        )

    def _convert(self, msg: msgs.ProjectedSonarImage, received_s: float) -> Event:
        assert self._context is not None
        unix_s, level = ping_from_image(msg, self._order, self.cfg.layout, self.cfg.calibration)
        return PingIn(self._context.run_time(unix_s), level, self.name, received_s)

    def start(self, context: LiveContext, emit: Callable[[Event], None]) -> None:
        """Subscribe (the domain's participant is created here)."""
        self._context = context
        self._sub.start(emit)

    def stop(self) -> None:
        """Unsubscribe and delete the participant; idempotent."""
        self._sub.stop()


class Ros2NavSource(Source):
    """Navigation from ``nav_msgs/Odometry`` on a ROS 2 topic.

    Position, attitude and body velocities come from the pose and twist (a -1 on a
    covariance diagonal marks the value unknown; a positive twist variance becomes the
    spread); the frames follow ``convention``.

    Parameters
    ----------
    cfg
        The ``[navigation]`` table (``driver = "ros2"``).
    """

    def __init__(self, cfg: Ros2NavConfig) -> None:
        self.cfg = cfg
        self.name = f"ros2 navigation {cfg.topic}"
        self._context: LiveContext | None = None
        self._sub = _Subscriber(
            self.name, cfg.domain_id, cfg.host, cfg.topic, msgs.Odometry, self._convert
        )

    def _convert(self, msg: msgs.Odometry, received_s: float) -> Event:
        assert self._context is not None
        nav = nav_from_odometry(msg, self.cfg.convention, self._context.run_time)
        return NavIn(nav.nav, nav.north_m, nav.east_m, nav.roll_rad, self.name, received_s)

    def start(self, context: LiveContext, emit: Callable[[Event], None]) -> None:
        """Subscribe."""
        self._context = context
        self._sub.start(emit)

    def stop(self) -> None:
        """Unsubscribe; idempotent."""
        self._sub.stop()


# -------------------------------------------------------------------------------- sink
def _finite_or_nan(x: object) -> float:
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return math.nan
    return v


def decision_message(
    output: LiveOutput, action_names: tuple[str, ...], unix_s: float, frame_id: str
) -> msgs.AvoidanceDecision:
    """The AvoidanceDecision of an output (as the bag export writes a decision).

    ``action`` is the commanded action (``"safe"`` while the safe command is out),
    ``takeover`` whether fewbeam is in control; without a decision (sonar lost) the arrays
    are empty and ``best_action`` is empty.
    """
    d = output.decision
    if d is None:
        names: list[str] = []
        p: list[float] = []
        loss: list[float] = []
        best = ""
    else:
        names = list(action_names) or list(d.collision_probability)
        for n in d.collision_probability:
            if n not in names:
                names.append(str(n))
        p = [_finite_or_nan(d.collision_probability.get(n, math.nan)) for n in names]
        loss = [_finite_or_nan(d.expected_loss.get(n, math.nan)) for n in names]
        best = str(d.best_action)
    return msgs.AvoidanceDecision(
        header=_header(unix_s, frame_id),
        action=str(output.action),
        best_action=best,
        takeover=bool(output.in_control),
        action_names=names,
        collision_probability=p,
        expected_loss=loss,
        health=int(output.health_flags) & 0xFFFFFFFF,
    )


def _flag_names(flags: int, kind: type[HealthFlag] | type[LiveFlag]) -> list[str]:
    return [str(f.name) for f in kind if f.value and (flags & f.value) == f.value]


def diagnostic_level(output: LiveOutput) -> int:
    """OK without faults (or only the avoider's benign ones); ERROR when the sonar is lost
    or there is no decision; WARN otherwise."""
    live = LiveFlag(int(output.live_flags))
    if LiveFlag.SONAR_LOST in live or output.decision is None:
        return DIAG_ERROR
    benign = Health(flags=HealthFlag(int(output.health_flags) & _all_bits(HealthFlag))).ok
    if live == LiveFlag.OK and benign:
        return DIAG_OK
    return DIAG_WARN


def _all_bits(kind: type[HealthFlag]) -> int:
    bits = 0
    for f in kind:
        bits |= int(f.value)
    return bits


def diagnostics_message(output: LiveOutput, name: str, unix_s: float) -> msgs.DiagnosticArray:
    """The health of an output as one ``DiagnosticStatus`` (key-values: the action, whether
    in control, risk per action, latency, and one key per flag set, value ``"true"``)."""
    health = _flag_names(int(output.health_flags), HealthFlag)
    live = _flag_names(int(output.live_flags), LiveFlag)
    values = [
        msgs.KeyValue("action", str(output.action)),
        msgs.KeyValue("in_control", "true" if output.in_control else "false"),
        msgs.KeyValue("health_flags", "|".join(health)),
        msgs.KeyValue("live_flags", "|".join(live)),
        msgs.KeyValue("latency_ms", f"{output.latency_s * 1e3:.3f}"),
    ]
    risk: Mapping[str, float] = output.risk or {}
    values += [msgs.KeyValue(f"risk.{k}", f"{_finite_or_nan(v):.6g}") for k, v in risk.items()]
    values += [msgs.KeyValue(f, "true") for f in (*health, *live)]
    level = diagnostic_level(output)
    message = "; ".join(output.messages) or ("ok" if level == DIAG_OK else "|".join(live + health))
    status = msgs.DiagnosticStatus(level, f"fewbeam: {name}", message, "fewbeam", values)
    return msgs.DiagnosticArray(_header(unix_s, ""), [status])


class Ros2Sink(Sink):
    """Decisions, set-points and health on ROS 2 topics.

    Topics (``namespace`` default ``/fewbeam``):

    - ``<namespace>/decision``: ``fewbeam_msgs/AvoidanceDecision``, every output;
    - ``<namespace>/in_control``: ``std_msgs/Bool``, every output;
    - ``<namespace>/setpoint/heading`` (rad, clockwise from north, NED),
      ``<namespace>/setpoint/depth`` (m, positive down) and
      ``<namespace>/setpoint/speed`` (m/s through the water): ``std_msgs/Float64``, only
      while fewbeam is in control;
    - ``diagnostics_topic`` (``/diagnostics``): ``diagnostic_msgs/DiagnosticArray``, on a
      change of level, flags or action, and at least every ``diagnostics_period_s``.

    ``publish`` writes to keep-last writers and returns; it never waits for a subscriber.

    Parameters
    ----------
    cfg
        The ``[[sinks]]`` table (``kind = "ros2"``).
    """

    def __init__(self, cfg: Ros2SinkConfig) -> None:
        self.cfg = cfg
        self.name = f"ros2 {cfg.namespace}"
        self._lease: DomainLease | None = None
        self._writers: dict[str, Any] = {}
        self._context: LiveContext | None = None
        self._last_diag_key: tuple[int, int, str, bool] | None = None
        self._last_diag_s = -math.inf

    def topic(self, leaf: str) -> str:
        """The ROS topic of one of the sink's outputs (``decision``, ``setpoint/heading``, …)."""
        return "/" + "/".join(p for p in (self.cfg.namespace.strip("/"), leaf) if p)

    def open(self, context: LiveContext) -> None:
        """Create the participant and the writers (on ``host``; loopback by default)."""
        from cyclonedds.pub import DataWriter
        from cyclonedds.topic import Topic

        if self._lease is not None:
            return
        self._context = context
        lease = DomainLease(self.cfg.domain_id, self.cfg.host, self.name)
        try:
            p = lease.participant
            assert p is not None
            specs: dict[str, tuple[str, type[Any]]] = {
                "decision": (self.topic("decision"), msgs.AvoidanceDecision),
                "in_control": (self.topic("in_control"), msgs.Bool),
                "heading": (self.topic("setpoint/heading"), msgs.Float64),
                "depth": (self.topic("setpoint/depth"), msgs.Float64),
                "speed": (self.topic("setpoint/speed"), msgs.Float64),
                "diagnostics": (self.cfg.diagnostics_topic, msgs.DiagnosticArray),
            }
            qos = writer_qos()
            self._writers = {
                key: DataWriter(p, Topic(p, dds_topic_name(topic), kind), qos=qos)
                for key, (topic, kind) in specs.items()
            }
        except BaseException:
            lease.release()
            raise
        self._lease = lease

    def publish(self, output: LiveOutput) -> None:
        """Write one output's messages (see the class docstring for which, when)."""
        ctx = self._context
        if self._lease is None or ctx is None:
            raise RuntimeError(f"{self.name}: publish before open")
        t = output.t_s if math.isfinite(output.t_s) else ctx.run_time(time.time())
        unix_s = ctx.unix_time(t)
        w = self._writers
        w["decision"].write(decision_message(output, ctx.action_names, unix_s, self.cfg.frame_id))
        w["in_control"].write(msgs.Bool(bool(output.in_control)))
        sp = output.setpoints
        if output.in_control and sp is not None:
            w["heading"].write(msgs.Float64(float(sp.heading_rad)))
            w["depth"].write(msgs.Float64(float(sp.depth_m)))
            w["speed"].write(msgs.Float64(float(sp.speed_mps)))
        key = (
            int(output.health_flags),
            int(output.live_flags),
            str(output.action),
            bool(output.in_control),
        )
        now = time.monotonic()
        if key != self._last_diag_key or now - self._last_diag_s >= self.cfg.diagnostics_period_s:
            w["diagnostics"].write(diagnostics_message(output, ctx.name, unix_s))
            self._last_diag_key, self._last_diag_s = key, now

    def close(self) -> None:
        """Delete the writers and the participant; idempotent."""
        lease, self._lease = self._lease, None
        self._writers = {}
        if lease is not None:
            lease.release()
