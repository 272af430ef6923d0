"""The live view: the avoider's channels to a Foxglove WebSocket server and/or an MCAP file.

One :class:`LiveView` builds every channel on a :class:`foxglove.Context` of its own and
turns each :class:`~fewbeam.live.LiveOutput` into messages; two thin sinks own where the
context's messages go: :class:`FoxgloveSink` (a WebSocket server on 127.0.0.1 unless the
configuration names an interface, plus an MCAP file when ``mcap`` is set) and
:class:`McapSink` (the same channels to an MCAP file only; it opens no socket).

Channels (``log_time`` is the output's run-clock time as UNIX time, in ns; see
``docs/live.md`` for the layouts):

- ``/fewbeam/echogram/<beam>`` (``foxglove.RawImage``): one beam's scrolling echogram,
  ``rgb8``, height = range bins (near at the top), width = the last ``echogram_pings``
  pings (newest at the right); cmocean *thermal* over a stated dB range, black = no level.
- ``/fewbeam/map/horizontal``, ``/fewbeam/map/vertical`` (``foxglove.Grid``): the polar
  map through zero elevation and through zero azimuth, resampled onto Cartesian grids in
  the body x-y and x-z planes (frame ``base_link_frd``), one float32 ``probability``.
- ``/fewbeam/risk`` (JSON): ``{action: P(collision | action)}``.
- ``/fewbeam/decision`` (JSON): action, control, flags, set-points, latency.
- ``/fewbeam/log`` (``foxglove.Log``): command changes (INFO), faults (WARNING, ERROR).
- ``/fewbeam/pose`` (``foxglove.PoseInFrame``): the vehicle in ``map_ned``.
- ``/fewbeam/tf`` (``foxglove.FrameTransform``): ``map_ned`` → ``base_link_frd``.

Frames follow ``docs/conventions.md`` and the bag exporter's names: ``map_ned`` (x north,
y east, z down; the mission's local origin), ``base_link_frd`` (the body frame: x forward,
y starboard, z down, origin at the sonar).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import foxglove
import numpy as np
import numpy.typing as npt
from foxglove.channels import (
    FrameTransformChannel,
    GridChannel,
    LogChannel,
    PoseInFrameChannel,
    RawImageChannel,
)
from foxglove.mcap import MCAPWriteOptions, MCAPWriter
from foxglove.messages import (
    FrameTransform,
    Grid,
    Log,
    LogLevel,
    PackedElementField,
    PackedElementFieldNumericType,
    Pose,
    PoseInFrame,
    Quaternion,
    RawImage,
    Timestamp,
    Vector2,
    Vector3,
)
from foxglove.websocket import WebSocketServer

from fewbeam.errors import ConfigError
from fewbeam.health import Health, HealthFlag
from fewbeam.live._config import FoxgloveSinkConfig, McapSinkConfig, _LiveViewConfig
from fewbeam.live._types import LiveContext, LiveFlag, LiveOutput, Sink
from fewbeam.rotation import quaternion_from_euler_zyx
from fewbeam.sonar import SonarGeometry

__all__ = [
    "BODY_FRAME",
    "TOPIC_DECISION",
    "TOPIC_ECHOGRAM",
    "TOPIC_LOG",
    "TOPIC_MAP",
    "TOPIC_POSE",
    "TOPIC_RISK",
    "TOPIC_TF",
    "WORLD_FRAME",
    "FoxgloveSink",
    "LiveView",
    "McapSink",
]

#: The mission's local NED frame (x north, y east, z down).
WORLD_FRAME = "map_ned"
#: The body frame (x forward, y starboard, z down; origin at the sonar).
BODY_FRAME = "base_link_frd"
#: Prefix of the per-beam echogram topics (``/fewbeam/echogram/<beam name>``).
TOPIC_ECHOGRAM = "/fewbeam/echogram"
#: Prefix of the map slice topics (``/fewbeam/map/horizontal``, ``/fewbeam/map/vertical``).
TOPIC_MAP = "/fewbeam/map"
TOPIC_RISK = "/fewbeam/risk"
TOPIC_DECISION = "/fewbeam/decision"
TOPIC_LOG = "/fewbeam/log"
TOPIC_POSE = "/fewbeam/pose"
TOPIC_TF = "/fewbeam/tf"

FloatArray = npt.NDArray[np.float64]
_NS = 1_000_000_000
#: Cells along the range axis of a map slice at most, unless ``map_cell_m`` is set.
_MAP_RANGE_CELLS = 128
_NUMBER_OR_NULL: dict[str, Any] = {"type": ["number", "null"]}
#: MCAP chunk size (bytes, uncompressed). A beam's consecutive echogram images share all
#: but one column, and zstd finds that only within a chunk: 32 MiB chunks (about 24 pings
#: of the paper's sonar, 2.5 s at 10 Hz) make the file ~10x smaller than the SDK's 1 MiB.
_MCAP_CHUNK_BYTES = 32 << 20


# ------------------------------------------------------------------ helpers
def _finite_or_none(x: object) -> float | None:
    """A float when ``x`` is a finite real number, else ``None`` (JSON has no NaN)."""
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _time_ns(unix_s: float) -> int:
    """UNIX time (s) as ns; the wall clock when it is not a usable time."""
    if math.isfinite(unix_s) and 0.0 <= unix_s < 2.0**63 / _NS:
        return round(unix_s * _NS)
    return time.time_ns()


def _stamp(ns: int) -> Timestamp:
    sec, nsec = divmod(ns, _NS)
    return Timestamp(sec=sec, nsec=nsec)


def _flag_names(flag_type: type[HealthFlag] | type[LiveFlag], bits: int) -> list[str]:
    return [f.name for f in flag_type if f.value and bits & f.value and f.name]


def _thermal_lut() -> npt.NDArray[np.uint8]:
    """256 colours: 0 = black (no level), 1..255 = cmocean *thermal*, low to high."""
    with warnings.catch_warnings():
        # cmocean builds its colour maps with an argument matplotlib 3.11 deprecates.
        warnings.simplefilter("ignore", DeprecationWarning)
        import cmocean

    rgba = np.asarray(cmocean.cm.thermal(np.linspace(0.0, 1.0, 255)), dtype=np.float64)
    lut = np.zeros((256, 3), dtype=np.uint8)
    lut[1:] = np.round(rgba[:, :3] * 255.0).astype(np.uint8)
    return lut


def _centre_index(edges: FloatArray) -> int:
    """Sector containing angle zero (the first one if there is a single sector), as the map."""
    if len(edges) <= 2:
        return 0
    return int(np.clip(np.searchsorted(edges, 0.0, side="right") - 1, 0, len(edges) - 2))


# ---------------------------------------------------------------- echogram
class _EchogramRing:
    """The last ``n_pings`` pings of every beam as colour-mapped ``rgb8`` columns.

    The ring is stored twice along time (columns ``c`` and ``c + n_pings``), so the image
    of the last ``n_pings`` pings, oldest first, is always one contiguous window of
    columns: each ping writes one column per beam, and each image is a single copy of that
    window into the message bytes.
    """

    def __init__(
        self, n_beams: int, n_bins: int, n_pings: int, db_range: tuple[float, float] | None
    ):
        self.n_pings = n_pings
        self.n_bins = n_bins
        self.db_range = db_range
        self._ring = np.zeros((n_beams, n_bins, 2 * n_pings, 3), dtype=np.uint8)
        self._next = 0
        self._lut = _thermal_lut()

    def choose_range(self, level_db: FloatArray) -> tuple[float, float] | None:
        """Fix the colour range from a ping (2nd-99.8th percentile); ``None`` if it cannot."""
        finite = level_db[np.isfinite(level_db)]
        if finite.size < 2:
            return None
        lo, hi = (float(v) for v in np.percentile(finite, [2.0, 99.8]))
        if not hi > lo:
            return None
        self.db_range = (lo, hi)
        return self.db_range

    def add(self, level_db: FloatArray) -> None:
        """Append one ping ``(n_beams, n_bins)`` (dB; NaN = no level, drawn black)."""
        if self.db_range is None:
            idx = np.zeros(level_db.shape, dtype=np.uint8)
        else:
            lo, hi = self.db_range
            with np.errstate(invalid="ignore"):
                x = (level_db - lo) * (254.0 / (hi - lo))
                idx = np.where(np.isnan(x), 0.0, np.clip(x, 0.0, 254.0) + 1.0).astype(np.uint8)
        rgb = self._lut[idx]
        c = self._next
        self._ring[:, :, c] = rgb
        self._ring[:, :, c + self.n_pings] = rgb
        self._next = (c + 1) % self.n_pings

    def image_bytes(self, beam: int) -> bytes:
        """Row-major ``rgb8`` bytes of beam ``beam``: rows = bins, columns = pings, oldest first."""
        s = self._next
        return self._ring[beam, :, s : s + self.n_pings].tobytes()


# --------------------------------------------------------------- map slices
class _SlicePlane:
    """The lookup from a Cartesian grid's cells to the polar cells of one map slice.

    The slice's plane has coordinates ``(u, v)``: ``u`` the body x (forward), ``v`` the
    body y (starboard, horizontal slice) or the body z (down, vertical slice). Each grid
    cell takes the probability of the polar cell ``(sector, range bin)`` containing its
    centre; cells outside the fan are NaN. Grid cell ``(row, col)`` has its corner at
    ``(u0 + col·cell, v0 + row·cell)``; rows run along ``v``, columns along ``u``.
    """

    def __init__(self, name: str, edges_rad: FloatArray, range_edges_m: FloatArray, cell_m: float):
        self.name = name
        self.n_sectors = len(edges_rad) - 1
        self.n_r = len(range_edges_m) - 1
        self.cell_m = cell_m
        # The angle of a point is atan2(sign * v, u): azimuth +starboard (+y), elevation +up (-z).
        sign = 1.0 if name == "horizontal" else -1.0
        r_max = float(range_edges_m[-1])
        theta = np.concatenate([np.linspace(edges_rad[0], edges_rad[-1], 721), edges_rad])
        u_pts = np.concatenate([[0.0], r_max * np.cos(theta)])
        v_pts = np.concatenate([[0.0], sign * r_max * np.sin(theta)])
        self.u0, self.v0 = float(u_pts.min()), float(v_pts.min())
        self.cols = max(1, math.ceil((float(u_pts.max()) - self.u0) / cell_m))
        self.rows = max(1, math.ceil((float(v_pts.max()) - self.v0) / cell_m))
        u = self.u0 + (np.arange(self.cols) + 0.5) * cell_m
        v = self.v0 + (np.arange(self.rows) + 0.5) * cell_m
        uu, vv = np.meshgrid(u, v)  # (rows, cols)
        r = np.hypot(uu, vv)
        ang = np.arctan2(sign * vv, uu)
        lo, hi = float(edges_rad[0]), float(edges_rad[-1])
        for shift in (2.0 * np.pi, -2.0 * np.pi):  # fans that reach past +-180 deg
            alt = ang + shift
            ang = np.where((ang <= lo) & (alt > lo) & (alt <= hi), alt, ang)
        j = np.searchsorted(edges_rad, ang, side="left") - 1  # edges[j] < ang <= edges[j+1]
        i = np.searchsorted(range_edges_m, r, side="left") - 1  # r[i] < r <= r[i+1]
        valid = (j >= 0) & (j < self.n_sectors) & (i >= 0) & (i < self.n_r)
        self.valid = valid.ravel()
        self.index = np.where(valid, j * self.n_r + i, 0).ravel()
        self._buf = np.empty(self.index.size, dtype=np.float32)
        if name == "horizontal":
            self.position = (self.u0, self.v0, 0.0)
            self.orientation = (0.0, 0.0, 0.0, 1.0)
        else:  # grid y -> body z: +90 deg about body x
            self.position = (self.u0, 0.0, self.v0)
            h = math.sqrt(0.5)
            self.orientation = (h, 0.0, 0.0, h)

    def grid(self, probability: FloatArray, stamp: Timestamp) -> Grid:
        """The ``foxglove.Grid`` of a slice ``(n_sectors, n_r)``: one float32 ``probability``."""
        flat = np.asarray(probability, dtype=np.float64).reshape(-1)
        self._buf[:] = flat[self.index]
        self._buf[~self.valid] = np.nan
        x, y, z = self.position
        qx, qy, qz, qw = self.orientation
        return Grid(
            timestamp=stamp,
            frame_id=BODY_FRAME,
            pose=Pose(
                position=Vector3(x=x, y=y, z=z),
                orientation=Quaternion(x=qx, y=qy, z=qz, w=qw),
            ),
            column_count=self.cols,
            cell_size=Vector2(x=self.cell_m, y=self.cell_m),
            row_stride=4 * self.cols,
            cell_stride=4,
            fields=[
                PackedElementField(
                    name="probability", offset=0, type=PackedElementFieldNumericType.Float32
                )
            ],
            data=self._buf.astype("<f4", copy=False).tobytes(),
        )


def map_cell_size_m(geometry: SonarGeometry, cell_m: float | None) -> float:
    """The map slices' cell size (m): ``cell_m``, else the bin length or ``max_range / 128``.

    Examples
    --------
    >>> g = SonarGeometry.paper_9beam()                 # 219 bins of 0.228 m to 50 m
    >>> map_cell_size_m(g, None), map_cell_size_m(g, 0.25)
    (0.390625, 0.25)
    """
    if cell_m is not None:
        return float(cell_m)
    return max(geometry.bin_length_m, geometry.max_range_m / _MAP_RANGE_CELLS)


def _echogram_channels(
    fox_context: foxglove.Context,
    g: SonarGeometry,
    options: _LiveViewConfig,
    metadata: Mapping[str, str],
) -> list[RawImageChannel]:
    """One ``RawImage`` channel per beam, its metadata saying how to read the image."""
    return [
        RawImageChannel(
            f"{TOPIC_ECHOGRAM}/{name}",
            context=fox_context,
            metadata={
                **metadata,
                "beam": name,
                "encoding": "rgb8",
                "rows": f"{g.n_bins} range bins, 0 to {g.max_range_m:g} m, near at the top",
                "columns": f"the last {options.echogram_pings} pings, newest at the right",
                "colour_map": "cmocean thermal; black = no level",
            },
        )
        for name in g.beam_names
    ]


def _risk_schema(action_names: Sequence[str]) -> dict[str, Any]:
    """The JSON schema of ``/fewbeam/risk``: ``P(collision | action)`` per action."""
    return {
        "title": "fewbeam.Risk",
        "type": "object",
        "description": "P(collision | action) per action; null when not finite",
        "properties": {a: _NUMBER_OR_NULL for a in action_names},
    }


#: The JSON schema of ``/fewbeam/decision``.
_DECISION_SCHEMA: dict[str, Any] = {
    "title": "fewbeam.Decision",
    "type": "object",
    "properties": {
        "t_s": {"type": "number"},
        "action": {"type": "string"},
        "in_control": {"type": "boolean"},
        "takeover": {"type": ["boolean", "null"]},
        "best_action": {"type": ["string", "null"]},
        "plan_collision_probability": _NUMBER_OR_NULL,
        "health_flags": {"type": "integer"},
        "health": {"type": "array", "items": {"type": "string"}},
        "live_flags": {"type": "integer"},
        "live": {"type": "array", "items": {"type": "string"}},
        "latency_s": _NUMBER_OR_NULL,
        "setpoints": {
            "type": ["object", "null"],
            "properties": {
                "heading_rad": {"type": "number"},
                "depth_m": {"type": "number"},
                "speed_mps": {"type": "number"},
            },
        },
    },
}


# ------------------------------------------------------------------- the view
class LiveView:
    """The live view's channels on one Foxglove context, and what an output becomes.

    Parameters
    ----------
    fox_context
        The :class:`foxglove.Context` the channels are created on (a server or MCAP writer
        attached to it receives them).
    context
        The run: the sonar layout (beams, bins, map sectors) and the action names.
    options
        The ``[[sinks]]`` table's view settings (``echogram_pings``, ``echogram_db``,
        ``map_cell_m``).

    Notes
    -----
    A message is built only for a channel that has a sink (a subscribed client or an MCAP
    file), except the echogram history, which takes every ping. Nothing in an output makes
    :meth:`log` raise: a ping of the wrong shape adds no echogram column, a map of the
    wrong shape is reported once on ``/fewbeam/log`` and not drawn, missing navigation
    publishes no pose, non-finite risks are JSON ``null``.
    """

    def __init__(
        self, fox_context: foxglove.Context, context: LiveContext, options: _LiveViewConfig
    ) -> None:
        g = context.geometry
        self._context = context
        self._geometry = g
        self._fctx = fox_context
        self._echo = _EchogramRing(g.n_beams, g.n_bins, options.echogram_pings, options.echogram_db)
        self._image_every = options.image_every_pings
        self._echo_added = 0
        self._maps_seen = 0
        cell = map_cell_size_m(g, options.map_cell_m)
        az, el = g.azimuth_edges_rad, g.elevation_edges_rad
        self._n_az, self._n_el = len(az) - 1, len(el) - 1
        self._j0, self._k0 = _centre_index(az), _centre_index(el)
        self._planes = {
            "horizontal": _SlicePlane("horizontal", az, g.range_edges_m, cell),
            "vertical": _SlicePlane("vertical", el, g.range_edges_m, cell),
        }
        meta_common = {"run": context.name}
        self._echo_channels = _echogram_channels(fox_context, g, options, meta_common)
        self._map_channels = {
            k: GridChannel(
                f"{TOPIC_MAP}/{k}",
                context=fox_context,
                metadata={**meta_common, "field": "probability", "cell_m": f"{cell:g}"},
            )
            for k in self._planes
        }
        self._risk = foxglove.Channel(
            TOPIC_RISK, schema=_risk_schema(context.action_names), context=fox_context
        )
        self._decision = foxglove.Channel(
            TOPIC_DECISION, schema=_DECISION_SCHEMA, context=fox_context
        )
        self._log = LogChannel(TOPIC_LOG, context=fox_context)
        self._pose = PoseInFrameChannel(TOPIC_POSE, context=fox_context)
        self._tf = FrameTransformChannel(TOPIC_TF, context=fox_context)
        self._last_command: tuple[str, bool] | None = None
        self._last_flags: tuple[int, int] | None = None
        self._reported: set[tuple[str, tuple[int, ...]]] = set()

    # ------------------------------------------------------------ properties
    @property
    def topics(self) -> tuple[str, ...]:
        """Every channel's topic, echograms first."""
        return (
            *(c.topic() for c in self._echo_channels),
            *(c.topic() for c in self._map_channels.values()),
            TOPIC_RISK,
            TOPIC_DECISION,
            TOPIC_LOG,
            TOPIC_POSE,
            TOPIC_TF,
        )

    @property
    def echogram_db_range(self) -> tuple[float, float] | None:
        """The echogram colour map's level range (dB), once known."""
        return self._echo.db_range

    def unsubscribed(self) -> tuple[str, ...]:
        """Topics no sink takes yet (no MCAP file and no client subscribed)."""
        chans: list[Any] = [
            *self._echo_channels,
            *self._map_channels.values(),
            self._risk,
            self._decision,
            self._log,
            self._pose,
            self._tf,
        ]
        return tuple(c.topic() for c in chans if not c.has_sinks())

    # ------------------------------------------------------------------ log
    def log(self, output: LiveOutput) -> None:
        """Log every channel's message for one output (at the output's time)."""
        ns = _time_ns(self._context.unix_time(output.t_s))
        stamp = _stamp(ns)
        self._log_echograms(output, ns, stamp)
        self._log_map(output, ns, stamp)
        self._log_risk(output, ns)
        self._log_decision(output, ns)
        self._log_events(output, ns, stamp)
        self._log_pose(output, ns, stamp)

    def close(self) -> None:
        """Close every channel (unadvertised from the server)."""
        for c in self._echo_channels:
            c.close()
        for m in self._map_channels.values():
            m.close()
        self._risk.close()
        self._decision.close()
        self._log.close()
        self._pose.close()
        self._tf.close()

    # -------------------------------------------------------------- channels
    def _line(self, ns: int, stamp: Timestamp, level: LogLevel, message: str) -> None:
        self._log.log(
            Log(timestamp=stamp, level=level, message=message, name=self._context.name),
            log_time=ns,
        )

    def _log_echograms(self, output: LiveOutput, ns: int, stamp: Timestamp) -> None:
        ping = output.ping
        if ping is None:
            return
        g = self._geometry
        level = np.asarray(ping.level_db)
        if level.shape != (g.n_beams, g.n_bins) or not np.issubdtype(level.dtype, np.number):
            return  # the avoider reports it (PING_MALFORMED)
        level = level.astype(np.float64, copy=False)
        chosen = self._echo.choose_range(level) if self._echo.db_range is None else None
        if chosen is not None:
            self._line(
                ns, stamp, LogLevel.Info,
                f"echogram colours: cmocean thermal from {chosen[0]:.1f} to {chosen[1]:.1f} dB "
                "(the 2nd and 99.8th percentiles of the first ping; set echogram_db to fix them)",
            )  # fmt: skip
        self._echo.add(level)
        self._echo_added += 1
        if (self._echo_added - 1) % self._image_every:
            return  # this ping is in the history; the image goes out with a later one
        n = self._echo.n_pings
        for b, ch in enumerate(self._echo_channels):
            if ch.has_sinks():
                ch.log(
                    RawImage(
                        timestamp=stamp,
                        frame_id=f"fewbeam_echogram_{g.beam_names[b]}",
                        width=n,
                        height=g.n_bins,
                        encoding="rgb8",
                        step=3 * n,
                        data=self._echo.image_bytes(b),
                    ),
                    log_time=ns,
                )

    def _slices(self, occupancy: Mapping[str, Any], ns: int, stamp: Timestamp) -> dict[str, Any]:
        n_r = self._geometry.n_bins
        shapes = {"horizontal": (self._n_az, n_r), "vertical": (self._n_el, n_r)}
        out: dict[str, Any] = {}
        for key, value in occupancy.items():
            a = np.asarray(value)
            if not np.issubdtype(a.dtype, np.number):
                a = np.empty((0,))
            if key == "3d" and a.size == self._n_az * self._n_el * n_r:
                a3 = a.reshape(self._n_az, self._n_el, n_r)
                out.setdefault("horizontal", a3[:, self._k0, :])
                out.setdefault("vertical", a3[self._j0, :, :])
            elif key in shapes and a.size == shapes[key][0] * shapes[key][1]:
                out[key] = a.reshape(shapes[key])
            elif (key, a.shape) not in self._reported:
                self._reported.add((key, a.shape))
                want = shapes.get(key, (self._n_az, self._n_el, n_r))
                self._line(
                    ns, stamp, LogLevel.Warning,
                    f"map grid {key!r} of shape {a.shape} does not fit the sonar layout "
                    f"(expected {want} cells): not drawn",
                )  # fmt: skip
        return out

    def _log_map(self, output: LiveOutput, ns: int, stamp: Timestamp) -> None:
        if not output.occupancy:
            return
        self._maps_seen += 1
        if (self._maps_seen - 1) % self._image_every:
            return
        if not any(c.has_sinks() for c in self._map_channels.values()):
            return
        for key, p in self._slices(output.occupancy, ns, stamp).items():
            ch = self._map_channels[key]
            if ch.has_sinks():
                ch.log(self._planes[key].grid(p, stamp), log_time=ns)

    def _log_risk(self, output: LiveOutput, ns: int) -> None:
        if not self._risk.has_sinks():
            return
        risk = {str(k): _finite_or_none(v) for k, v in output.risk.items()}
        self._risk.log(risk, log_time=ns)

    def _log_decision(self, output: LiveOutput, ns: int) -> None:
        if not self._decision.has_sinks():
            return
        d, sp = output.decision, output.setpoints
        msg = {
            "t_s": _finite_or_none(output.t_s),
            "action": str(output.action),
            "in_control": bool(output.in_control),
            "takeover": None if d is None else bool(d.takeover),
            "best_action": None if d is None else str(d.best_action),
            "plan_collision_probability": (
                None if d is None else _finite_or_none(d.plan_collision_probability)
            ),
            "health_flags": int(output.health_flags),
            "health": _flag_names(HealthFlag, int(output.health_flags)),
            "live_flags": int(output.live_flags),
            "live": _flag_names(LiveFlag, int(output.live_flags)),
            "latency_s": _finite_or_none(output.latency_s),
            "setpoints": None
            if sp is None
            else {
                "heading_rad": _finite_or_none(sp.heading_rad),
                "depth_m": _finite_or_none(sp.depth_m),
                "speed_mps": _finite_or_none(sp.speed_mps),
            },
        }
        self._decision.log(msg, log_time=ns)

    def _log_events(self, output: LiveOutput, ns: int, stamp: Timestamp) -> None:
        command = (str(output.action), bool(output.in_control))
        if command != self._last_command:
            self._line(ns, stamp, LogLevel.Info, self._command_text(output))
            self._last_command = command
        flags = (int(output.health_flags), int(output.live_flags))
        if flags == self._last_flags:
            return
        first = self._last_flags is None
        self._last_flags = flags
        health, live = flags
        if health == 0 and live == 0:
            if not first:
                self._line(ns, stamp, LogLevel.Info, "health OK")
            return
        if live & LiveFlag.SONAR_LOST or health & HealthFlag.BLIND:
            level = LogLevel.Error
        elif live or not Health(flags=HealthFlag(health)).ok:
            level = LogLevel.Warning
        else:
            level = LogLevel.Info
        lines = [str(m) for m in output.messages]
        if not lines:
            names = _flag_names(HealthFlag, health) + _flag_names(LiveFlag, live)
            lines = ["health: " + ", ".join(names)]
        for line in lines:
            self._line(ns, stamp, level, line)

    def _command_text(self, output: LiveOutput) -> str:
        who = "fewbeam commands" if output.in_control else "the helm commands"
        text = f"t = {output.t_s:.2f} s: {who}, action {output.action}"
        d = output.decision
        if d is not None:
            p = _finite_or_none(d.plan_collision_probability)
            if p is not None:
                text += f" (P(collision | plan) = {p:.3f})"
        return text

    def _log_pose(self, output: LiveOutput, ns: int, stamp: Timestamp) -> None:
        nav_in = output.nav
        if nav_in is None or not (self._pose.has_sinks() or self._tf.has_sinks()):
            return
        nav = nav_in.nav
        pos = [_finite_or_none(v) for v in (nav_in.north_m, nav_in.east_m, nav.depth_m)]
        heading = _finite_or_none(nav.heading_rad)
        if heading is None or any(v is None for v in pos):
            return  # a pose needs a position and a heading
        pitch = _finite_or_none(nav.pitch_rad) or 0.0
        roll = _finite_or_none(nav_in.roll_rad) or 0.0
        qx, qy, qz, qw = quaternion_from_euler_zyx(roll, pitch, heading)
        x, y, z = (float(v) for v in pos)  # type: ignore[arg-type]
        self._pose.log(
            PoseInFrame(
                timestamp=stamp,
                frame_id=WORLD_FRAME,
                pose=Pose(
                    position=Vector3(x=x, y=y, z=z),
                    orientation=Quaternion(x=qx, y=qy, z=qz, w=qw),
                ),
            ),
            log_time=ns,
        )
        self._tf.log(
            FrameTransform(
                timestamp=stamp,
                parent_frame_id=WORLD_FRAME,
                child_frame_id=BODY_FRAME,
                translation=Vector3(x=x, y=y, z=z),
                rotation=Quaternion(x=qx, y=qy, z=qz, w=qw),
            ),
            log_time=ns,
        )


# ------------------------------------------------------------------- sinks
def _mcap_path(raw: str, base_dir: Path) -> Path:
    p = Path(raw).expanduser()
    return p if p.is_absolute() else Path(base_dir) / p


def _open_mcap(path: Path, fctx: foxglove.Context, key: str) -> MCAPWriter:
    """An MCAP writer of ``fctx``'s channels; never overwrites an earlier run's file."""
    if path.exists():
        raise ConfigError(
            f"the MCAP file {path} already exists (a live run never overwrites one): "
            "move it away or name another file",
            key=key,
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        # One compression thread: smaller files (matches across the whole chunk) and no
        # worker threads competing with the avoider on a small vehicle computer.
        options = MCAPWriteOptions(chunk_size=_MCAP_CHUNK_BYTES, compression_threads=0)
        return foxglove.open_mcap(path, context=fctx, writer_options=options)
    except OSError as e:
        raise ConfigError(f"cannot create the MCAP file {path}: {e}", key=key) from e


class _ViewSink(Sink):
    """What both sinks share: a view on a context of their own, opened once, closed once."""

    wants_map = True

    def __init__(self, options: _LiveViewConfig) -> None:
        self._options = options
        self._view: LiveView | None = None
        self._fctx: foxglove.Context | None = None
        self._writer: MCAPWriter | None = None

    @property
    def view(self) -> LiveView:
        """The channels (after :meth:`open`)."""
        if self._view is None:
            raise RuntimeError(f"the {self.name} sink is not open")
        return self._view

    def _open_view(self, context: LiveContext) -> foxglove.Context:
        if self._view is not None:
            raise RuntimeError(f"the {self.name} sink is already open")
        fctx = foxglove.Context()
        self._view = LiveView(fctx, context, self._options)
        self._fctx = fctx
        return fctx

    def publish(self, output: LiveOutput) -> None:
        """Log one output on every channel.

        Quick: the SDK queues messages per client and drops the oldest for a slow one; the
        MCAP writer compresses a chunk when it is full (milliseconds, every ~24 pings).
        """
        self.view.log(output)

    def _close_view(self) -> None:
        writer, view = self._writer, self._view
        self._writer = self._view = self._fctx = None
        try:
            if writer is not None:
                writer.close()
        finally:
            if view is not None:
                view.close()


class FoxgloveSink(_ViewSink):
    """The live view: a Foxglove WebSocket server, and an MCAP file when ``mcap`` is set.

    Parameters
    ----------
    cfg
        The ``[[sinks]]`` table: ``host`` (127.0.0.1 unless the file names an interface),
        ``port`` (0 = ephemeral, see :attr:`port`), ``mcap`` and the view settings.
    base_dir
        Where a relative ``mcap`` path lives.

    Notes
    -----
    The server speaks the ``foxglove.sdk.v1`` WebSocket subprotocol (the Foxglove app's);
    clients that offer only the older ``foxglove.websocket.v1`` are refused by this SDK
    version. It advertises no capability: clients can subscribe, not publish.
    """

    name = "foxglove"

    def __init__(self, cfg: FoxgloveSinkConfig, base_dir: Path) -> None:
        super().__init__(cfg)
        self._cfg = cfg
        self._base_dir = Path(base_dir)
        self._server: WebSocketServer | None = None
        self._port: int | None = None

    @property
    def port(self) -> int:
        """The port the server listens on (the ephemeral one when ``port = 0``)."""
        if self._port is None:
            raise RuntimeError("the foxglove sink is not open: it has no port yet")
        return self._port

    @property
    def url(self) -> str:
        """``ws://host:port`` to open in the Foxglove app."""
        host = f"[{self._cfg.host}]" if ":" in self._cfg.host else self._cfg.host
        return f"ws://{host}:{self.port}"

    @property
    def mcap_path(self) -> Path | None:
        """The MCAP file, when one is written."""
        return None if self._cfg.mcap is None else _mcap_path(self._cfg.mcap, self._base_dir)

    def open(self, context: LiveContext) -> None:
        """Create the channels, open the MCAP file, then start the server.

        Raises
        ------
        ConfigError
            The MCAP file exists or cannot be created; the port cannot be bound.
        """
        fctx = self._open_view(context)
        try:
            path = self.mcap_path
            if path is not None:
                self._writer = _open_mcap(path, fctx, "sinks.mcap")
            try:
                server = foxglove.start_server(
                    name=f"fewbeam {context.name}",
                    host=self._cfg.host,
                    port=self._cfg.port,
                    context=fctx,
                )
            except RuntimeError as e:
                raise ConfigError(
                    f"the Foxglove server cannot listen on {self._cfg.host}:{self._cfg.port} "
                    f"({e}); free the port or use port = 0 for an ephemeral one",
                    key="sinks.port",
                ) from e
        except BaseException:
            self._close_view()
            raise
        self._server = server
        self._port = int(server.port)

    def close(self) -> None:
        """Stop the server (its port is free again), finish the MCAP file; idempotent."""
        server, self._server = self._server, None
        try:
            if server is not None:
                server.stop()
        finally:
            self._port = None
            self._close_view()


class McapSink(_ViewSink):
    """The live view's channels to an MCAP file only (no server, no socket).

    Parameters
    ----------
    cfg
        The ``[[sinks]]`` table: ``path`` and the view settings.
    base_dir
        Where a relative ``path`` lives.
    """

    name = "mcap"

    def __init__(self, cfg: McapSinkConfig, base_dir: Path) -> None:
        super().__init__(cfg)
        self._cfg = cfg
        self._base_dir = Path(base_dir)

    @property
    def path(self) -> Path:
        """The MCAP file."""
        return _mcap_path(self._cfg.path, self._base_dir)

    def open(self, context: LiveContext) -> None:
        """Create the channels and the MCAP file.

        Raises
        ------
        ConfigError
            The file exists or cannot be created.
        """
        fctx = self._open_view(context)
        try:
            self._writer = _open_mcap(self.path, fctx, "sinks.path")
        except BaseException:
            self._close_view()
            raise

    def close(self) -> None:
        """Finish the MCAP file (summary and index written); idempotent."""
        self._close_view()
