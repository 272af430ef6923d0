"""Blue Robotics and Cerulean sonars through ``bluerobotics-ping``: a Ping2 fan, the
Omniscan 450, the Ping360 (docs/live.md, "Ping-protocol sonars").

Each source talks the Ping protocol to its device(s) over UDP or serial on one reader
thread (:class:`~fewbeam.live._brping_link.LinkWorker`), decodes frames with brping's
message classes, converts the samples to dB with ``[sonar.calibration]``
(:func:`~fewbeam.live._brping_levels.counts_to_level_db`), puts them on the geometry's
range bins (:func:`~fewbeam.live._brping_levels.resample_to_bins`) and emits
:class:`~fewbeam.live._types.PingIn` events. A frame it cannot use (truncated, bad
checksum, inconsistent lengths, an out-of-range gain index) is an
:class:`~fewbeam.live._types.InputFault`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from brping import definitions as d

from fewbeam.live._brping_levels import PING2_GAIN_DB, counts_to_level_db, resample_to_bins
from fewbeam.live._brping_link import DeviceLink, LinkWorker
from fewbeam.live._brping_protocol import (
    PAYLOADS_OMNISCAN450,
    PAYLOADS_PING1D,
    PAYLOADS_PING360,
    encode,
    request,
)
from fewbeam.live._config import (
    BeamConfig,
    Omniscan450Config,
    Ping2FanConfig,
    Ping360Config,
)
from fewbeam.live._types import PingIn
from fewbeam.sonar import SonarGeometry

__all__ = [
    "DeviceClock",
    "FanAssembler",
    "Omniscan450Source",
    "Ping2FanSource",
    "Ping360Source",
    "ping360_plan",
    "ping360_timing",
]

FloatArray = npt.NDArray[np.float64]

#: Seconds between handshakes sent to a device that has not answered one.
HELLO_RETRY_S = 2.0
#: Ping360 sample period tick (s) and the firmware's limits (Blue Robotics ping-viewer).
PING360_TICK_S = 25e-9
PING360_MIN_SAMPLE_PERIOD = 80
PING360_MAX_SAMPLES = 1200
PING360_MIN_SAMPLES = 200
PING360_TX_US = (5, 500)


def _link(
    beam: str, payloads: Mapping[int, Any], port: BeamConfig | Omniscan450Config | Ping360Config
) -> DeviceLink:
    """The link to the device at ``port`` (its ``udp`` or ``serial`` and ``baudrate``).

    Messages name it after the beam(s) it serves and where it is.
    """
    where = f"udp {port.udp}" if port.udp is not None else f"serial {port.serial}"
    return DeviceLink(
        f"beam {beam} ({where})",
        payloads,
        udp=port.udp,
        serial=port.serial,
        baudrate=port.baudrate,
    )


# --------------------------------------------------------------------- assembling
class FanAssembler:
    """Rows of one ping from devices that answer one after another.

    A ping opens with the first row to arrive and closes when every beam has a row, when
    ``window_s`` has passed since it opened, or when a beam delivers a second row (that row
    opens the next ping). Beams without a row are NaN.

    Examples
    --------
    >>> a = FanAssembler(2, 3, window_s=0.05)
    >>> a.add(0, np.zeros(3), unix_s=10.0, mono_s=1.0)
    []
    >>> [p[1].tolist() for p in a.add(1, np.ones(3), unix_s=10.01, mono_s=1.01)]
    [[[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]]
    >>> a.add(0, np.zeros(3), unix_s=11.0, mono_s=2.0)
    []
    >>> [bool(np.isnan(p[1][1]).all()) for p in a.poll(2.1)]
    [True]
    """

    def __init__(self, n_beams: int, n_bins: int, window_s: float) -> None:
        self.n_beams = n_beams
        self.n_bins = n_bins
        self.window_s = window_s
        self._rows: FloatArray | None = None
        self._filled: set[int] = set()
        self._opened_unix = math.nan
        self._opened_mono = math.nan
        self._last_mono = math.nan

    def add(
        self, beam: int, row: FloatArray, *, unix_s: float, mono_s: float
    ) -> list[tuple[float, FloatArray, float]]:
        """Add one beam's row; the pings completed, as ``(first unix s, rows, last mono s)``."""
        out: list[tuple[float, FloatArray, float]] = []
        if self._rows is not None and beam in self._filled:
            out.append(self._close())
        if self._rows is None:
            self._rows = np.full((self.n_beams, self.n_bins), np.nan)
            self._opened_unix, self._opened_mono = unix_s, mono_s
        self._rows[beam] = row
        self._filled.add(beam)
        self._last_mono = mono_s
        if len(self._filled) == self.n_beams:
            out.append(self._close())
        return out

    def poll(self, mono_s: float) -> list[tuple[float, FloatArray, float]]:
        """Close the open ping if its window has passed."""
        if self._rows is not None and mono_s - self._opened_mono >= self.window_s:
            return [self._close()]
        return []

    @property
    def deadline(self) -> float:
        """When the open ping's window ends (monotonic s; inf if none is open)."""
        return self._opened_mono + self.window_s if self._rows is not None else math.inf

    def _close(self) -> tuple[float, FloatArray, float]:
        assert self._rows is not None
        ping = (self._opened_unix, self._rows, self._last_mono)
        self._rows = None
        self._filled = set()
        return ping


# ------------------------------------------------------------------------- Ping2 fan
@dataclass
class _Ping2State:
    beam: int
    answered: bool = False
    hello_s: float = -math.inf
    last_profile_s: float = math.nan
    last_ping_number: int | None = None
    silent_reported: bool = False
    info: dict[str, int] = field(default_factory=dict)


class Ping2FanSource(LinkWorker):
    """N Ping2 echosounders, one beam each, as one few-beam sonar.

    Parameters
    ----------
    cfg
        ``[sonar]`` with ``driver = "ping2_fan"``: one ``[[sonar.beams]]`` entry per device,
        each with ``udp = "host:port"`` or ``serial`` (+ ``baudrate``).
    geometry
        The layout built from ``cfg`` (its beam order is the devices' order).

    Notes
    -----
    Per device, on opening: ``general_request`` of ``protocol_version``,
    ``device_information`` and ``general_info`` (repeated every 2 s until the device
    answers); on its answer ``set_speed_of_sound``, ``set_mode_auto`` (0 with a fixed
    ``gain_setting``: then ``set_range`` 0 to ``max_range_m`` and ``set_gain_setting``;
    1 with ``gain_setting = "auto"``),
    ``set_ping_interval`` (the geometry's ping interval) and ``set_ping_enable``; with
    ``trigger = "continuous"`` also ``continuous_start`` of ``profile`` (stopped on
    :meth:`stop`). With ``trigger = "request"`` a ``general_request`` for ``profile`` goes to
    every device each ping interval. A profile with the same ``ping_number`` as the device's
    last is not a new ping and is dropped. Pings are assembled by :class:`FanAssembler`
    (``assemble_s``) and stamped with the first profile's arrival (the devices stamp
    nothing). A device silent for ``max(1 s, 5 ping intervals)`` is reported once and
    handshaken again (it may have restarted and lost its settings); its row is NaN
    meanwhile.
    """

    def __init__(self, cfg: Ping2FanConfig, geometry: SonarGeometry) -> None:
        if len(cfg.beams) != geometry.n_beams:
            raise ValueError(
                f"ping2_fan: {len(cfg.beams)} devices but the geometry has {geometry.n_beams} beams"
            )
        links = [_link(b.name, PAYLOADS_PING1D, b) for b in cfg.beams]
        super().__init__("ping2_fan", links)
        self.cfg = cfg
        self.geometry = geometry
        self._state = {id(link): _Ping2State(beam=k) for k, link in enumerate(links)}
        self._assembler = FanAssembler(geometry.n_beams, geometry.n_bins, cfg.assemble_s)
        self._interval_s = geometry.ping_interval_s
        self._silence_s = max(1.0, 5.0 * self._interval_s)
        self._next_request_s = 0.0
        self._started_s = math.nan
        self.n_pings = 0

    # ------------------------------------------------------------------ hooks
    def _on_open(self, link: DeviceLink, now: float) -> None:
        if math.isnan(self._started_s):
            self._started_s = now
        self._hello(link, now)

    def _hello(self, link: DeviceLink, now: float) -> None:
        st = self._state[id(link)]
        st.hello_s = now
        for mid in (d.COMMON_PROTOCOL_VERSION, d.COMMON_DEVICE_INFORMATION, d.PING1D_GENERAL_INFO):
            self.send(link, request(mid))

    def _configure(self, link: DeviceLink) -> None:
        c = self.cfg
        frames = [
            encode(
                d.PING1D_SET_SPEED_OF_SOUND,
                PAYLOADS_PING1D,
                speed_of_sound=round(c.sound_speed_mps * 1000),
            )
        ]
        if c.gain_setting == "auto":
            frames.append(encode(d.PING1D_SET_MODE_AUTO, PAYLOADS_PING1D, mode_auto=1))
        else:
            frames += [
                encode(d.PING1D_SET_MODE_AUTO, PAYLOADS_PING1D, mode_auto=0),
                encode(
                    d.PING1D_SET_RANGE,
                    PAYLOADS_PING1D,
                    scan_start=0,
                    scan_length=round(self.geometry.max_range_m * 1000),
                ),
                encode(d.PING1D_SET_GAIN_SETTING, PAYLOADS_PING1D, gain_setting=c.gain_setting),
            ]
        frames += [
            encode(
                d.PING1D_SET_PING_INTERVAL,
                PAYLOADS_PING1D,
                ping_interval=min(65535, max(1, round(self._interval_s * 1000))),
            ),
            encode(d.PING1D_SET_PING_ENABLE, PAYLOADS_PING1D, ping_enabled=1),
        ]
        if c.trigger == "continuous":
            frames.append(encode(d.PING1D_CONTINUOUS_START, PAYLOADS_PING1D, id=d.PING1D_PROFILE))
        for f in frames:
            self.send(link, f)

    def _on_stop(self) -> None:
        if self.cfg.trigger == "continuous":
            stop = encode(d.PING1D_CONTINUOUS_STOP, PAYLOADS_PING1D, id=d.PING1D_PROFILE)
            for link in self._links:
                self.send(link, stop)

    def _on_message(self, link: DeviceLink, msg: Any, now: float) -> None:
        st = self._state[id(link)]
        mid = msg.message_id
        if mid == d.PING1D_PROFILE:
            self._on_profile(link, st, msg, now)
        elif mid == d.COMMON_PROTOCOL_VERSION:
            if not st.answered:
                st.answered = True
                st.info["protocol"] = msg.version_major
                self._configure(link)
        elif mid == d.COMMON_DEVICE_INFORMATION:
            st.info["device_type"] = msg.device_type
        elif mid == d.PING1D_GENERAL_INFO:
            st.info["firmware_major"] = msg.firmware_version_major
        elif mid == d.COMMON_NACK:
            name = PAYLOADS_PING1D.get(msg.nacked_id, {}).get("name", str(msg.nacked_id))
            text = bytes(msg.nack_message).decode("ascii", "replace").strip("\x00 ")
            self.fault(f"{link.label}: device refused {name}" + (f": {text}" if text else ""))

    def _on_profile(self, link: DeviceLink, st: _Ping2State, msg: Any, now: float) -> None:
        data = bytes(msg.profile_data)
        n = len(data)
        if n == 0 or msg.profile_data_length != n:
            self.fault(
                f"{link.label}: profile with {n} points but profile_data_length "
                f"{msg.profile_data_length}; rejected"
            )
            return
        if msg.scan_length <= 0:
            self.fault(f"{link.label}: profile with scan_length {msg.scan_length} mm; rejected")
            return
        if st.last_ping_number is not None and msg.ping_number == st.last_ping_number:
            return  # the same acoustic ping asked for twice
        st.last_ping_number = msg.ping_number
        start_m, length_m = msg.scan_start / 1000.0, msg.scan_length / 1000.0
        counts = np.frombuffer(data, dtype=np.uint8)
        ranges = start_m + (np.arange(n) + 0.5) * (length_m / n)
        try:
            level = counts_to_level_db(
                counts,
                ranges,
                self.cfg.calibration,
                gain_setting=msg.gain_setting,
                gain_db=PING2_GAIN_DB,
            )
        except ValueError as exc:
            self.fault(f"{link.label}: profile rejected: {exc}")
            return
        row = resample_to_bins(level, start_m, length_m, self.geometry.range_edges_m)
        st.last_profile_s = now
        st.silent_reported = False
        for ping in self._assembler.add(st.beam, row, unix_s=time.time(), mono_s=now):
            self.emit_ping(ping)

    def _tick(self, now: float) -> float:
        for ping in self._assembler.poll(now):
            self.emit_ping(ping)
        deadline = self._assembler.deadline
        for link in self._links:
            st = self._state[id(link)]
            if not link.is_open:
                continue
            if not st.answered and now - st.hello_s >= HELLO_RETRY_S:
                self._hello(link, now)
            last = st.last_profile_s if not math.isnan(st.last_profile_s) else self._started_s
            if not st.silent_reported and now - last > self._silence_s:
                st.silent_reported = True
                st.answered = False  # a device that restarted needs its settings again
                self.fault(
                    f"{link.label}: no profile for {now - last:.1f} s; its row is NaN "
                    "until it answers"
                )
            if not st.answered:
                deadline = min(deadline, st.hello_s + HELLO_RETRY_S)
        if self.cfg.trigger == "request":
            if now >= self._next_request_s:
                self._next_request_s = max(self._next_request_s + self._interval_s, now)
                profile = request(d.PING1D_PROFILE)
                for link in self._links:
                    if self._state[id(link)].answered:
                        self.send(link, profile)
            deadline = min(deadline, self._next_request_s)
        return deadline


# ----------------------------------------------------------------------- Omniscan 450
class DeviceClock:
    """A device's "ms since power-up" stamps on the host's UNIX clock.

    The offset is the smallest ``arrival - stamp`` seen (the stamp plus the least transport
    delay); it is re-anchored when the stamps go backwards (the device restarted) or when a
    message arrives more than ``slack_s`` later than the offset predicts (clock drift).
    """

    def __init__(self, slack_s: float = 2.0) -> None:
        self._offset_s = math.nan
        self._last_ms = -1
        self._slack_s = slack_s

    def unix_s(self, stamp_ms: int, arrival_unix_s: float) -> float:
        seen = arrival_unix_s - stamp_ms / 1000.0
        if (
            math.isnan(self._offset_s)
            or stamp_ms < self._last_ms
            or seen - self._offset_s > self._slack_s
        ):
            self._offset_s = seen
        self._offset_s = min(self._offset_s, seen)
        self._last_ms = stamp_ms
        return self._offset_s + stamp_ms / 1000.0


class Omniscan450Source(LinkWorker):
    """The Cerulean Omniscan 450: ``os_mono_profile`` pings, one beam per channel.

    Parameters
    ----------
    cfg
        ``[sonar]`` with ``driver = "omniscan450"``; beam ``k`` is the device's channel
        ``k`` (one beam for a single-channel device).
    geometry
        The layout built from ``cfg``.

    Notes
    -----
    On opening it requests ``device_information`` (every 2 s until answered); on the answer
    it sends ``set_speed_of_sound`` and ``os_ping_params`` (start 0, length
    ``max_range_m``, ``msec_per_ping`` the ping interval, ``gain_index``, ``num_results``,
    enable 1), after which the device streams ``os_mono_profile``; :meth:`stop` sends
    ``os_ping_params`` with enable 0. ``pwr_results`` are u16 scaled from ``min_pwr_db`` to
    ``max_pwr_db`` (dB, the device's own scale): those dB are the "counts" of the
    calibration with 1 dB per count (``db_per_count`` is not used), then ``offset_db``,
    ``gain_db[gain_index]`` and the TVG apply. ``t_s`` comes from the device's
    ``timestamp_ms`` (see :class:`DeviceClock`).
    """

    def __init__(self, cfg: Omniscan450Config, geometry: SonarGeometry) -> None:
        link = _link(",".join(b.name for b in cfg.beams), PAYLOADS_OMNISCAN450, cfg)
        super().__init__("omniscan450", [link])
        self.cfg = cfg
        self.geometry = geometry
        self._link = link
        self._answered = False
        self._hello_s = -math.inf
        self._clock = DeviceClock()
        self._assembler = FanAssembler(geometry.n_beams, geometry.n_bins, cfg.assemble_s)
        self._cal = cfg.calibration.model_copy(update={"db_per_count": 1.0})
        self._silence_s = max(2.0, 10.0 * geometry.ping_interval_s)
        self._last_profile_s = math.nan
        self._silent_reported = False
        self.n_pings = 0

    def _ping_params(self, enable: int) -> bytes:
        c = self.cfg
        return encode(
            d.OMNISCAN450_OS_PING_PARAMS,
            PAYLOADS_OMNISCAN450,
            start_mm=0,
            length_mm=round(self.geometry.max_range_m * 1000),
            msec_per_ping=max(0, round(self.geometry.ping_interval_s * 1000)),
            pulse_len_percent=c.pulse_len_percent,
            filter_duration_percent=c.filter_duration_percent,
            gain_index=c.gain_index,
            num_results=c.num_results,
            enable=enable,
        )

    def _on_open(self, link: DeviceLink, now: float) -> None:
        self._hello_s = now
        self.send(link, request(d.COMMON_DEVICE_INFORMATION))

    def _on_stop(self) -> None:
        if self._answered:
            self.send(self._link, self._ping_params(0))

    def _on_message(self, link: DeviceLink, msg: Any, now: float) -> None:
        mid = msg.message_id
        if mid == d.COMMON_DEVICE_INFORMATION and not self._answered:
            self._answered = True
            self.send(
                link,
                encode(
                    d.OMNISCAN450_SET_SPEED_OF_SOUND,
                    PAYLOADS_OMNISCAN450,
                    speed_of_sound=round(self.cfg.sound_speed_mps * 1000),
                ),
            )
            self.send(link, self._ping_params(1))
        elif mid == d.OMNISCAN450_OS_MONO_PROFILE:
            self._on_profile(link, msg, now)
        elif mid == d.COMMON_NACK:
            name = PAYLOADS_OMNISCAN450.get(msg.nacked_id, {}).get("name", str(msg.nacked_id))
            self.fault(f"{link.label}: device refused {name}")

    def _on_profile(self, link: DeviceLink, msg: Any, now: float) -> None:
        data = bytes(msg.pwr_results)
        n = int(msg.num_results)
        if n == 0 or len(data) != 2 * n:
            self.fault(
                f"{link.label}: os_mono_profile with {len(data)} bytes of results but "
                f"num_results {n}; rejected"
            )
            return
        lo, hi = float(msg.min_pwr_db), float(msg.max_pwr_db)
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi < lo:
            self.fault(f"{link.label}: os_mono_profile power scale {lo}..{hi} dB; rejected")
            return
        if msg.length_mm <= 0:
            self.fault(f"{link.label}: os_mono_profile with length_mm {msg.length_mm}; rejected")
            return
        beam = int(msg.channel_number)
        if beam >= self.geometry.n_beams:
            self.fault(
                f"{link.label}: os_mono_profile of channel {beam}, but only "
                f"{self.geometry.n_beams} beam(s) configured; rejected"
            )
            return
        start_m, length_m = msg.start_mm / 1000.0, msg.length_mm / 1000.0
        device_db = lo + np.frombuffer(data, dtype="<u2").astype(np.float64) / 65535.0 * (hi - lo)
        ranges = start_m + (np.arange(n) + 0.5) * (length_m / n)
        gain = int(msg.gain_index)
        try:
            level = counts_to_level_db(device_db, ranges, self._cal, gain_setting=gain)
        except ValueError as exc:
            self.fault(f"{link.label}: os_mono_profile rejected: {exc}")
            return
        row = resample_to_bins(level, start_m, length_m, self.geometry.range_edges_m)
        self._last_profile_s = now
        self._silent_reported = False
        unix_s = self._clock.unix_s(int(msg.timestamp_ms), time.time())
        for ping in self._assembler.add(beam, row, unix_s=unix_s, mono_s=now):
            self.emit_ping(ping)

    def _tick(self, now: float) -> float:
        for ping in self._assembler.poll(now):
            self.emit_ping(ping)
        if not self._link.is_open:
            return self._assembler.deadline
        if self._answered:
            last = self._last_profile_s if not math.isnan(self._last_profile_s) else self._hello_s
            if not self._silent_reported and now - last > self._silence_s:
                self._silent_reported = True
                self._answered = False  # ask again: a restarted device needs its parameters
                self.fault(f"{self._link.label}: no os_mono_profile for {now - last:.1f} s")
            return self._assembler.deadline
        if now - self._hello_s >= HELLO_RETRY_S:
            self._on_open(self._link, now)
        return min(self._assembler.deadline, self._hello_s + HELLO_RETRY_S)


# --------------------------------------------------------------------------- Ping360
def ping360_timing(
    max_range_m: float,
    sound_speed_mps: float,
    n_bins: int,
    number_of_samples: int | None = None,
    transmit_duration_us: int | None = None,
) -> tuple[int, int, int]:
    """``(number_of_samples, sample_period ticks, transmit_duration µs)`` for a range.

    The samples reach ``max_range_m``: ``sample_period = 2 R / (N c 25 ns)``, at least 80
    ticks (fewer samples when the range is short). Transmit duration, unless given, follows
    Blue Robotics' ping-viewer: ``8000 R / c`` µs, at least 2.5 sample periods, at most
    ``min(500 µs, 64 sample periods)`` and at least 5 µs.

    Examples
    --------
    >>> ping360_timing(50.0, 1500.0, 1200)
    (1200, 2222, 267)
    >>> ping360_timing(50.0, 1500.0, 200)
    (200, 13333, 500)
    """
    n = number_of_samples or min(PING360_MAX_SAMPLES, max(PING360_MIN_SAMPLES, n_bins))
    period = round(2.0 * max_range_m / (n * sound_speed_mps * PING360_TICK_S))
    if period < PING360_MIN_SAMPLE_PERIOD:
        period = PING360_MIN_SAMPLE_PERIOD
        n_fit = int(2.0 * max_range_m / (period * sound_speed_mps * PING360_TICK_S))
        n = max(PING360_MIN_SAMPLES, min(n, n_fit))
    period_us = period * PING360_TICK_S * 1e6
    if transmit_duration_us is None:
        tx = max(2.5 * period_us, 8000.0 * max_range_m / sound_speed_mps)
        tx = min(tx, PING360_TX_US[1], 64.0 * period_us)
        transmit_duration_us = max(PING360_TX_US[0], round(tx))
    return n, period, int(transmit_duration_us)


def ping360_plan(cfg: Ping360Config) -> list[tuple[int, tuple[int, ...]]]:
    """The head angles of one sweep, port to starboard, with the beams each belongs to.

    Beam ``b`` is centred on head angle ``head_angle_grad`` if given, else ``head_zero_grad +
    azimuth / 0.9 deg``; it takes the angles ``centre + j step`` with
    ``-w/2 <= j step 0.9 deg < w/2`` (``w`` its azimuth width).

    Examples
    --------
    >>> from fewbeam.live._config import BeamConfig
    >>> beams = tuple(BeamConfig(name=n, azimuth_deg=a, azimuth_width_deg=9.0,
    ...               elevation_width_deg=20.0) for n, a in (("P", -9.0), ("S", 0.0)))
    >>> plan = ping360_plan(Ping360Config(driver="ping360", udp="127.0.0.1:9092",
    ...                     beams=beams, step_grad=5, head_zero_grad=200))
    >>> plan
    [(185, (0,)), (190, (0,)), (195, (1,)), (200, (1,))]
    """
    grad_deg = 0.9
    entries: dict[int, tuple[float, list[int]]] = {}
    for b, beam in enumerate(cfg.beams):
        if beam.head_angle_grad is not None:
            centre = beam.head_angle_grad
        else:
            centre = cfg.head_zero_grad + round(beam.azimuth_deg / grad_deg)
        half = beam.azimuth_width_deg / 2.0
        j_lo = math.ceil(-half / (cfg.step_grad * grad_deg) - 1e-9)
        j = j_lo
        while j * cfg.step_grad * grad_deg < half - 1e-9:
            angle = (centre + j * cfg.step_grad) % 400
            az = beam.azimuth_deg + j * cfg.step_grad * grad_deg
            entry = entries.setdefault(angle, (az, []))
            entry[1].append(b)
            j += 1
    ordered = sorted(entries.items(), key=lambda kv: kv[1][0])
    return [(angle, tuple(beams)) for angle, (_, beams) in ordered]


class Ping360Source(LinkWorker):
    """A Ping360 scanning a sector: the head sweeps every beam's angles, then a ping goes out.

    Parameters
    ----------
    cfg
        ``[sonar]`` with ``driver = "ping360"``.
    geometry
        The layout built from ``cfg``.

    Notes
    -----
    After the device answers ``protocol_version``, each head angle of :func:`ping360_plan`
    is asked for with a ``transducer`` command (mode 1, ``transmit = 1``; the
    ``auto_transmit`` mode is not used, so the sweep is exactly the configured sector) and
    the next one is sent when its ``device_data`` arrives (or after ``angle_timeout_s``,
    reported). The sweep runs port to starboard, then back. A beam's levels are the power
    mean, bin by bin, over its angles; a beam none of whose angles answered is NaN. The
    ping's ``t_s`` is the last angle's arrival. :meth:`stop` sends ``motor_off``.
    """

    def __init__(self, cfg: Ping360Config, geometry: SonarGeometry) -> None:
        link = _link("sector", PAYLOADS_PING360, cfg)
        super().__init__("ping360", [link])
        self.cfg = cfg
        self.geometry = geometry
        self._link = link
        self.plan = ping360_plan(cfg)
        self.n_samples, self.sample_period, self.transmit_duration_us = ping360_timing(
            geometry.max_range_m,
            cfg.sound_speed_mps,
            geometry.n_bins,
            cfg.number_of_samples,
            cfg.transmit_duration_us,
        )
        self._answered = False
        self._hello_s = -math.inf
        self._order = list(range(len(self.plan)))
        self._pos = 0
        self._waiting_since = math.nan
        self._missed = 0
        self._last_unix = math.nan
        self._last_mono = math.nan
        self._reset_sums()
        self.n_pings = 0

    def _reset_sums(self) -> None:
        shape = (self.geometry.n_beams, self.geometry.n_bins)
        self._power = np.zeros(shape)
        self._count = np.zeros(shape, dtype=np.int64)

    def _on_open(self, link: DeviceLink, now: float) -> None:
        self._hello_s = now
        self.send(link, request(d.COMMON_PROTOCOL_VERSION))

    def _on_stop(self) -> None:
        if self._answered:
            self.send(self._link, encode(d.PING360_MOTOR_OFF, PAYLOADS_PING360))

    def _transmit(self, now: float) -> None:
        angle, _ = self.plan[self._order[self._pos]]
        self._waiting_since = now
        self.send(
            self._link,
            encode(
                d.PING360_TRANSDUCER,
                PAYLOADS_PING360,
                mode=1,
                gain_setting=self.cfg.gain_setting,
                angle=angle,
                transmit_duration=self.transmit_duration_us,
                sample_period=self.sample_period,
                transmit_frequency=self.cfg.transmit_frequency_khz,
                number_of_samples=self.n_samples,
                transmit=1,
                reserved=0,
            ),
        )

    def _advance(self, now: float) -> None:
        self._pos += 1
        self._waiting_since = math.nan
        if self._pos >= len(self._order):
            self._finish_sweep()
            self._order.reverse()
            self._pos = 0
        self._transmit(now)

    def _finish_sweep(self) -> None:
        if np.isfinite(self._last_unix):
            with np.errstate(divide="ignore", invalid="ignore"):
                level = np.where(
                    self._count > 0,
                    10.0 * np.log10(self._power / np.maximum(self._count, 1)),
                    np.nan,
                )
            self.n_pings += 1
            self.emit(
                PingIn(self.context.run_time(self._last_unix), level, self.name, self._last_mono)
            )
        self._reset_sums()
        self._last_unix = math.nan

    def _on_message(self, link: DeviceLink, msg: Any, now: float) -> None:
        mid = msg.message_id
        if mid in (d.COMMON_PROTOCOL_VERSION, d.COMMON_DEVICE_INFORMATION):
            if not self._answered:
                self._answered = True
                self._transmit(now)
        elif mid in (d.PING360_DEVICE_DATA, d.PING360_AUTO_DEVICE_DATA):
            self._on_data(link, msg, now)
        elif mid == d.COMMON_NACK:
            name = PAYLOADS_PING360.get(msg.nacked_id, {}).get("name", str(msg.nacked_id))
            self.fault(f"{link.label}: device refused {name}")

    def _on_data(self, link: DeviceLink, msg: Any, now: float) -> None:
        if math.isnan(self._waiting_since):
            return  # not asked for (a late answer after its timeout)
        angle, beams = self.plan[self._order[self._pos]]
        if msg.angle != angle:
            return  # an answer to an earlier command
        data = bytes(msg.data)
        n = len(data)
        if n == 0 or msg.data_length != n or msg.number_of_samples != n:
            self.fault(
                f"{link.label}: device_data at angle {msg.angle} with {n} bytes, data_length "
                f"{msg.data_length}, number_of_samples {msg.number_of_samples}; rejected"
            )
            self._advance(now)
            return
        if msg.sample_period <= 0:
            self.fault(f"{link.label}: device_data with sample_period 0; rejected")
            self._advance(now)
            return
        dr = msg.sample_period * PING360_TICK_S * self.cfg.sound_speed_mps / 2.0
        ranges = (np.arange(n) + 0.5) * dr
        counts = np.frombuffer(data, dtype=np.uint8)
        try:
            level = counts_to_level_db(
                counts, ranges, self.cfg.calibration, gain_setting=msg.gain_setting
            )
        except ValueError as exc:
            self.fault(f"{link.label}: device_data rejected: {exc}")
            self._advance(now)
            return
        row = resample_to_bins(level, 0.0, n * dr, self.geometry.range_edges_m)
        good = np.isfinite(row)
        power = np.where(good, np.power(10.0, np.where(good, row, 0.0) / 10.0), 0.0)
        for b in beams:
            self._power[b] += power
            self._count[b] += good
        self._last_unix, self._last_mono = time.time(), now
        self._missed = 0
        self._advance(now)

    def _tick(self, now: float) -> float:
        if not self._link.is_open:
            return math.inf
        if not self._answered:
            if now - self._hello_s >= HELLO_RETRY_S:
                self._on_open(self._link, now)
            return self._hello_s + HELLO_RETRY_S
        if not math.isnan(self._waiting_since):
            if now - self._waiting_since > self.cfg.angle_timeout_s:
                angle, _ = self.plan[self._order[self._pos]]
                self.fault(
                    f"{self._link.label}: no device_data for angle {angle} within "
                    f"{self.cfg.angle_timeout_s:g} s; skipped"
                )
                self._missed += 1
                if self._missed >= len(self.plan):  # a whole sweep unanswered: start over
                    self._missed = 0
                    self._answered = False
                    self._waiting_since = math.nan
                    self._on_open(self._link, now)
                    return self._hello_s + HELLO_RETRY_S
                self._advance(now)
            return self._waiting_since + self.cfg.angle_timeout_s
        return math.inf
