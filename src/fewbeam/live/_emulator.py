"""Ping-protocol devices on 127.0.0.1 UDP ports: a Ping2 fan, a Ping360, an Omniscan 450.

For trying ``fewbeam live`` without hardware (``fewbeam emulate CONFIG``: the Ping2s of a
``ping2_fan`` configuration, on its own addresses) and for the tests.

Every device answers the requests a real one answers, with frames built by
``bluerobotics-ping``'s own :class:`brping.PingMessage` (and parses what it receives with
brping's :class:`brping.PingParser`): nothing of fewbeam's protocol code is used here, so
the sources are tested against brping's encoding, not their own.

The echoes follow a small physical model (:class:`EchoModel`): a volume-reverberation
background falling as ``20 log10 R`` over a constant noise floor, its power drawn from an
exponential distribution per sample (Rayleigh amplitude) with a seeded
:class:`numpy.random.Generator`, plus injected point targets (device, range, level) that
add their echo power over one pulse length. A device reports ``level + gain`` in counts of
0.5 dB (the default ``[sonar.calibration]`` scale), clipped to 0-255, so a target injected
into device ``k`` is an echo at its range in beam ``k``.

Usage::

    with Ping2Emulator(3, seed=1) as emu:
        emu.inject_target(2, range_m=15.0, level_db=45.0)
        ... connect to emu.addresses ...

One thread serves every socket of an emulator; :meth:`close` stops it and closes them.
"""

from __future__ import annotations

import contextlib
import ipaddress
import math
import selectors
import socket
import struct
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from brping import definitions as d
from brping.pingmessage import PingMessage, PingParser

from fewbeam.errors import ConfigError, InputError
from fewbeam.live._brping_protocol import PAYLOADS_OMNISCAN450, PAYLOADS_PING1D, PAYLOADS_PING360
from fewbeam.live._config import LiveConfig, Ping2FanConfig

__all__ = [
    "COUNT_DB",
    "EchoModel",
    "Omniscan450Emulator",
    "Ping2Emulator",
    "Ping360Emulator",
    "emulate_fan",
    "parse_target",
    "ping2_gain_db",
]

#: dB per count of the emulated devices' samples.
COUNT_DB = 0.5
_PING2_GAINS = (0.6, 1.8, 5.5, 12.9, 30.2, 66.1, 144.0)


def ping2_gain_db(index: int) -> float:
    """The emulated Ping2's receive gain (dB) at a gain setting: 20 log10 of the published
    factor."""
    return 20.0 * math.log10(_PING2_GAINS[index])


def frame(message_id: int, payloads: dict[int, Any], src: int = 1, **fields: Any) -> bytes:
    """A frame built with brping's PingMessage."""
    msg = PingMessage(message_id, payload_dict=payloads)
    msg.src_device_id = src
    for k, v in fields.items():
        setattr(msg, k, v)
    return bytes(msg.pack_msg_data())


@dataclass
class EchoModel:
    """Received levels (dB, the devices' arbitrary reference) along one beam.

    Parameters
    ----------
    reverb_1m_db
        Volume reverberation at 1 m; it falls as ``20 log10 R`` (two-way spreading
        ``40 log R`` less the ``20 log R`` growth of the insonified volume).
    noise_db
        The receiver's noise floor.
    absorption_db_per_m
        Two-way absorption (dB/m of range).
    """

    reverb_1m_db: float = 40.0
    noise_db: float = 20.0
    absorption_db_per_m: float = 0.06

    def levels_db(
        self,
        range_m: np.ndarray,
        rng: np.random.Generator,
        targets: list[tuple[float, float]],
        pulse_m: float,
    ) -> np.ndarray:
        """One profile's received levels: fluctuating background plus target echoes."""
        r = np.maximum(range_m, 1.0)
        reverb = self.reverb_1m_db - 20.0 * np.log10(r) - self.absorption_db_per_m * r
        mean_power = np.power(10.0, reverb / 10.0) + 10.0 ** (self.noise_db / 10.0)
        power = mean_power * rng.exponential(1.0, size=range_m.shape)
        step = float(range_m[1] - range_m[0]) if range_m.size > 1 else pulse_m
        for target_range, level in targets:
            offset = np.abs(range_m - target_range)
            near = offset <= pulse_m / 2.0
            if offset.min() <= step:  # at least the sample nearest the target
                near[np.argmin(offset)] = True
            power = power + np.where(near, 10.0 ** (level / 10.0), 0.0)
        return np.asarray(10.0 * np.log10(power), dtype=np.float64)


class _UdpDevices:
    """N emulated devices, each on its own UDP socket, served by one thread."""

    payloads: dict[int, Any] = PAYLOADS_PING1D

    def __init__(self, n: int, *, host: str = "127.0.0.1", ports: list[int] | None = None) -> None:
        if host not in ("127.0.0.1", "::1", "localhost"):
            raise ValueError(f"the emulator binds loopback only (got {host!r})")
        self._socks: list[socket.socket] = []
        self._parsers = [PingParser(self.payloads) for _ in range(n)]
        self._peers: list[Any] = [None] * n
        self.silent = [False] * n
        self.received: list[list[int]] = [[] for _ in range(n)]
        self._corrupt: list[str | None] = [None] * n
        self._lock = threading.Lock()
        try:
            for k in range(n):
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                self._socks.append(s)
                s.bind((host, 0 if ports is None else ports[k]))
                s.setblocking(False)
        except OSError:
            self._close_sockets()
            raise
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="ping-emulator", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ control
    @property
    def addresses(self) -> list[str]:
        """``"127.0.0.1:port"`` of each device."""
        return [f"{s.getsockname()[0]}:{s.getsockname()[1]}" for s in self._socks]

    def set_silent(self, k: int, silent: bool = True) -> None:
        """Device ``k`` stops (or resumes) answering anything."""
        self.silent[k] = silent

    def corrupt_next(self, k: int, kind: str) -> None:
        """The next data frame of device ``k`` goes out with a wrong checksum
        (``"checksum"``) or cut to half its length (``"truncate"``)."""
        if kind not in ("checksum", "truncate"):
            raise ValueError(kind)
        self._corrupt[k] = kind

    def wait_received(self, message_id: int, timeout: float, k: int | None = None) -> bool:
        """Whether device ``k`` (or every device) received ``message_id`` within ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self._lock:
                got = [message_id in r for i, r in enumerate(self.received) if k in (None, i)]
            if all(got):
                return True
            time.sleep(0.01)
        return False

    def send_raw(self, k: int, data: bytes) -> None:
        """Send arbitrary bytes from device ``k`` to whoever last talked to it."""
        with self._lock:
            self._send(k, data)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)
        self._close_sockets()

    def __enter__(self) -> _UdpDevices:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ serving
    def _close_sockets(self) -> None:
        for s in self._socks:
            s.close()

    def _send(self, k: int, data: bytes, *, data_frame: bool = False) -> None:
        peer = self._peers[k]
        if peer is None or self.silent[k]:
            return
        kind = self._corrupt[k] if data_frame else None
        if kind == "checksum":
            data = data[:-2] + bytes([data[-2] ^ 0x5A, data[-1]])
        elif kind == "truncate":
            data = data[: len(data) // 2]
        if kind is not None:
            self._corrupt[k] = None
        with contextlib.suppress(OSError):
            self._socks[k].sendto(data, peer)

    def _serve(self) -> None:
        sel = selectors.DefaultSelector()
        for k, s in enumerate(self._socks):
            sel.register(s, selectors.EVENT_READ, k)
        try:
            while not self._stop.is_set():
                for key, _ in sel.select(0.01):
                    k = key.data
                    try:
                        data, peer = self._socks[k].recvfrom(65535)
                    except OSError:
                        continue
                    if self.silent[k]:
                        continue
                    self._peers[k] = peer
                    for byte in data:
                        if self._parsers[k].parse_byte(byte) == PingParser.NEW_MESSAGE:
                            msg = self._parsers[k].rx_msg
                            with self._lock:
                                self.received[k].append(msg.message_id)
                                self._handle(k, msg)
                with self._lock:
                    self._periodic(time.monotonic())
        finally:
            sel.close()

    def _handle(self, k: int, msg: PingMessage) -> None:
        raise NotImplementedError

    def _periodic(self, now: float) -> None:
        pass


@dataclass
class _Ping2State:
    speed_of_sound: int = 1_500_000
    mode_auto: int = 1
    scan_start: int = 0
    scan_length: int = 30_000
    gain_setting: int = 3
    ping_interval: int = 100
    ping_enabled: int = 1
    continuous: bool = False
    next_ping_s: float = 0.0
    ping_number: int = 0
    #: ``(range at injection m, level dB, closing speed m/s, injection monotonic s)``.
    targets: list[tuple[float, float, float, float]] = field(default_factory=list)


class Ping2Emulator(_UdpDevices):
    """N Ping2 echosounders (Ping1D protocol) on ephemeral loopback UDP ports.

    Answers ``general_request`` and the older empty-payload requests of
    ``protocol_version``, ``device_information``, ``general_info``, ``profile``, ``range``,
    ``gain_setting``, ``mode_auto``, ``speed_of_sound``, ``ping_interval``; acks
    ``set_speed_of_sound``, ``set_mode_auto``, ``set_range``, ``set_gain_setting``,
    ``set_ping_interval``, ``set_ping_enable``; streams profiles at its ping interval after
    ``continuous_start`` (until ``continuous_stop``). In auto mode it keeps its scan window
    and gain (an auto mode's choices are the device's own and are not modelled).
    """

    payloads = PAYLOADS_PING1D

    def __init__(
        self,
        n_devices: int = 3,
        *,
        seed: int = 0,
        model: EchoModel | None = None,
        host: str = "127.0.0.1",
        ports: list[int] | None = None,
    ) -> None:
        self.model = model or EchoModel()
        self.rng = np.random.default_rng(seed)
        self.state = [_Ping2State() for _ in range(n_devices)]
        self.profiles_sent = [0] * n_devices
        super().__init__(n_devices, host=host, ports=ports)

    def inject_target(
        self, k: int, range_m: float, level_db: float, *, closing_mps: float = 0.0
    ) -> None:
        """A point target in device ``k``'s beam at ``range_m`` with echo level ``level_db``;
        with ``closing_mps`` its range shrinks at that speed (the vehicle approaching it),
        down to 0.5 m."""
        with self._lock:
            self.state[k].targets.append((range_m, level_db, closing_mps, time.monotonic()))

    def clear_targets(self, k: int | None = None) -> None:
        with self._lock:
            for i, st in enumerate(self.state):
                if k is None or i == k:
                    st.targets.clear()

    # ------------------------------------------------------------------ device
    def profile_frame(self, k: int) -> bytes:
        """Ping once: a ``profile`` frame of device ``k`` from the echo model."""
        st = self.state[k]
        st.ping_number += 1
        n = 200
        start, length = st.scan_start / 1000.0, st.scan_length / 1000.0
        c = st.speed_of_sound / 1000.0
        ranges = start + (np.arange(n) + 0.5) * length / n
        transmit_us = 200
        now = time.monotonic()
        targets = [(max(0.5, r - v * (now - t0)), lv) for r, lv, v, t0 in st.targets]
        level = self.model.levels_db(ranges, self.rng, targets, c * transmit_us * 1e-6 / 2)
        counts = np.clip(np.round((level + ping2_gain_db(st.gain_setting)) / COUNT_DB), 0, 255)
        counts = counts.astype(np.uint8)
        peak = int(np.argmax(counts))
        self.profiles_sent[k] += 1
        return frame(
            d.PING1D_PROFILE,
            PAYLOADS_PING1D,
            distance=round(ranges[peak] * 1000),
            confidence=100 if st.targets else 0,
            transmit_duration=transmit_us,
            ping_number=st.ping_number,
            scan_start=st.scan_start,
            scan_length=st.scan_length,
            gain_setting=st.gain_setting,
            profile_data_length=n,
            profile_data=counts.tobytes(),
        )

    def _reply(self, k: int, requested: int) -> bytes | None:
        st = self.state[k]
        if requested == d.PING1D_PROFILE:
            return None  # sent as a data frame by the caller
        replies = {
            d.COMMON_PROTOCOL_VERSION: dict(version_major=1, version_minor=0, version_patch=0),
            d.COMMON_DEVICE_INFORMATION: dict(
                device_type=1,
                device_revision=2,
                firmware_version_major=3,
                firmware_version_minor=29,
                firmware_version_patch=0,
            ),
            d.PING1D_GENERAL_INFO: dict(
                firmware_version_major=3,
                firmware_version_minor=29,
                voltage_5=5000,
                ping_interval=st.ping_interval,
                gain_setting=st.gain_setting,
                mode_auto=st.mode_auto,
            ),
            d.PING1D_RANGE: dict(scan_start=st.scan_start, scan_length=st.scan_length),
            d.PING1D_GAIN_SETTING: dict(gain_setting=st.gain_setting),
            d.PING1D_MODE_AUTO: dict(mode_auto=st.mode_auto),
            d.PING1D_SPEED_OF_SOUND: dict(speed_of_sound=st.speed_of_sound),
            d.PING1D_PING_INTERVAL: dict(ping_interval=st.ping_interval),
        }
        fields = replies.get(requested)
        if fields is None:
            return frame(
                d.COMMON_NACK, PAYLOADS_PING1D, nacked_id=requested, nack_message=b"unknown id\x00"
            )
        return frame(requested, PAYLOADS_PING1D, **fields)

    def _handle(self, k: int, msg: PingMessage) -> None:
        st = self.state[k]
        mid = msg.message_id
        requested: int | None = None
        if mid == d.COMMON_GENERAL_REQUEST:
            requested = msg.requested_id
        elif msg.payload_length == 0 and mid in PAYLOADS_PING1D:
            requested = mid  # the older request: an empty message of the wanted id
        if requested is not None:
            if requested == d.PING1D_PROFILE:
                self._send(k, self.profile_frame(k), data_frame=True)
            else:
                reply = self._reply(k, requested)
                if reply is not None:
                    self._send(k, reply)
            return
        setters = {
            d.PING1D_SET_SPEED_OF_SOUND: ("speed_of_sound",),
            d.PING1D_SET_MODE_AUTO: ("mode_auto",),
            d.PING1D_SET_RANGE: ("scan_start", "scan_length"),
            d.PING1D_SET_GAIN_SETTING: ("gain_setting",),
            d.PING1D_SET_PING_INTERVAL: ("ping_interval",),
            d.PING1D_SET_PING_ENABLE: ("ping_enabled",),
        }
        if mid in setters:
            for name in setters[mid]:
                setattr(st, name, int(getattr(msg, name)))
            self._send(k, frame(d.COMMON_ACK, PAYLOADS_PING1D, acked_id=mid))
        elif mid == d.PING1D_CONTINUOUS_START and msg.id == d.PING1D_PROFILE:
            st.continuous = True
            st.next_ping_s = time.monotonic()
        elif mid == d.PING1D_CONTINUOUS_STOP and msg.id == d.PING1D_PROFILE:
            st.continuous = False
        else:
            self._send(
                k, frame(d.COMMON_NACK, PAYLOADS_PING1D, nacked_id=mid, nack_message=b"\x00")
            )

    def _periodic(self, now: float) -> None:
        for k, st in enumerate(self.state):
            if st.continuous and st.ping_enabled and now >= st.next_ping_s:
                st.next_ping_s = max(st.next_ping_s + st.ping_interval / 1000.0, now)
                self._send(k, self.profile_frame(k), data_frame=True)


class Ping360Emulator(_UdpDevices):
    """A Ping360 on a loopback UDP port: answers ``protocol_version`` and
    ``device_information``, and each ``transducer`` command with ``transmit = 1`` with a
    ``device_data`` of the commanded angle, samples from :class:`EchoModel` (gain as
    ``gain_setting * 6 dB``, an emulator choice: the Ping360's gains are not published).
    Targets are ``(angle_grad, range_m, level_db)``: the echo appears at angles within
    ``target_halfwidth_grad`` of its angle.
    """

    payloads = PAYLOADS_PING360

    def __init__(self, *, seed: int = 0, model: EchoModel | None = None) -> None:
        self.model = model or EchoModel()
        self.rng = np.random.default_rng(seed)
        self.targets: list[tuple[int, float, float]] = []
        self.target_halfwidth_grad = 3
        self.angles: list[int] = []
        super().__init__(1)

    @property
    def address(self) -> str:
        return self.addresses[0]

    def _handle(self, k: int, msg: PingMessage) -> None:
        mid = msg.message_id
        if mid == d.COMMON_GENERAL_REQUEST:
            if msg.requested_id == d.COMMON_PROTOCOL_VERSION:
                self._send(k, frame(d.COMMON_PROTOCOL_VERSION, PAYLOADS_PING360, version_major=1))
            elif msg.requested_id == d.COMMON_DEVICE_INFORMATION:
                self._send(k, frame(d.COMMON_DEVICE_INFORMATION, PAYLOADS_PING360, device_type=2))
            return
        if mid == d.PING360_TRANSDUCER and msg.transmit == 1:
            self.angles.append(int(msg.angle))
            n = int(msg.number_of_samples)
            c = 1500.0
            dr = msg.sample_period * 25e-9 * c / 2.0
            ranges = (np.arange(n) + 0.5) * dr
            near = [
                (r, lvl)
                for a, r, lvl in self.targets
                if min((msg.angle - a) % 400, (a - msg.angle) % 400) <= self.target_halfwidth_grad
            ]
            level = self.model.levels_db(
                ranges, self.rng, near, c * msg.transmit_duration * 1e-6 / 2
            )
            counts = np.clip(np.round((level + 6.0 * msg.gain_setting) / COUNT_DB), 0, 255)
            self._send(
                k,
                frame(
                    d.PING360_DEVICE_DATA,
                    PAYLOADS_PING360,
                    mode=1,
                    gain_setting=msg.gain_setting,
                    angle=msg.angle,
                    transmit_duration=msg.transmit_duration,
                    sample_period=msg.sample_period,
                    transmit_frequency=msg.transmit_frequency,
                    number_of_samples=n,
                    data_length=n,
                    data=counts.astype(np.uint8).tobytes(),
                ),
                data_frame=True,
            )


class Omniscan450Emulator(_UdpDevices):
    """An Omniscan 450 on a loopback UDP port: answers ``device_information``; after
    ``os_ping_params`` with enable 1 streams ``os_mono_profile`` (u16 results scaled over
    ``min_pwr_db``..``max_pwr_db``) at ``msec_per_ping`` until enable 0."""

    payloads = PAYLOADS_OMNISCAN450

    def __init__(self, *, seed: int = 0, model: EchoModel | None = None) -> None:
        self.model = model or EchoModel()
        self.rng = np.random.default_rng(seed)
        self.targets: list[tuple[float, float]] = []
        self.params: dict[str, Any] = {}
        self.enabled = False
        self._next_s = 0.0
        self._ping_number = 0
        self._boot_s = time.monotonic()
        super().__init__(1)

    @property
    def address(self) -> str:
        return self.addresses[0]

    def profile_frame(self) -> bytes:
        p = self.params
        n = int(p.get("num_results", 600))
        start, length = p.get("start_mm", 0) / 1000.0, p.get("length_mm", 20_000) / 1000.0
        ranges = start + (np.arange(n) + 0.5) * length / n
        level = self.model.levels_db(ranges, self.rng, self.targets, 0.05)
        lo, hi = float(np.floor(level.min())), float(np.ceil(level.max()))
        scaled = np.round((level - lo) / (hi - lo) * 65535.0).astype("<u2")
        self._ping_number += 1
        return frame(
            d.OMNISCAN450_OS_MONO_PROFILE,
            PAYLOADS_OMNISCAN450,
            ping_number=self._ping_number,
            start_mm=p.get("start_mm", 0),
            length_mm=p.get("length_mm", 20_000),
            timestamp_ms=round((time.monotonic() - self._boot_s) * 1000),
            ping_hz=450_000,
            gain_index=max(0, int(p.get("gain_index", 0))),
            num_results=n,
            sos_dmps=15000,
            channel_number=0,
            pulse_duration_sec=1e-4,
            analog_gain=1.0,
            max_pwr_db=hi,
            min_pwr_db=lo,
            pwr_results=scaled.tobytes(),
        )

    def _handle(self, k: int, msg: PingMessage) -> None:
        mid = msg.message_id
        if mid == d.COMMON_GENERAL_REQUEST and msg.requested_id == d.COMMON_DEVICE_INFORMATION:
            self._send(k, frame(d.COMMON_DEVICE_INFORMATION, PAYLOADS_OMNISCAN450, device_type=3))
        elif mid == d.OMNISCAN450_OS_PING_PARAMS:
            self.params = {name: getattr(msg, name) for name in msg.payload_field_names}
            self.enabled = bool(msg.enable)
            self._next_s = time.monotonic()

    def _periodic(self, now: float) -> None:
        if self.enabled and now >= self._next_s:
            self._next_s = max(
                self._next_s + max(self.params.get("msec_per_ping", 50), 10) / 1000, now
            )
            self._send(0, self.profile_frame(), data_frame=True)


def unpack_u16(data: bytes) -> tuple[int, ...]:
    """Little-endian u16 values (for checks in tests)."""
    return struct.unpack(f"<{len(data) // 2}H", data)


def parse_target(text: str, beam_names: Sequence[str]) -> tuple[int, float, float, float]:
    """``BEAM:RANGE_M:LEVEL_DB[:CLOSING_MPS]`` (a beam by name or index) as numbers.

    Raises
    ------
    InputError
        Not four or three fields, an unknown beam, or a number that is not one.
    """
    parts = text.split(":")
    if len(parts) not in (3, 4):
        raise InputError(
            f"--target {text!r}: expected BEAM:RANGE_M:LEVEL_DB[:CLOSING_MPS], e.g. S:15:45"
        )
    beam, *numbers = parts
    if beam in beam_names:
        k = list(beam_names).index(beam)
    elif beam.isdigit() and int(beam) < len(beam_names):
        k = int(beam)
    else:
        raise InputError(
            f"--target {text!r}: no beam {beam!r}; the beams are {', '.join(beam_names)}"
        )
    try:
        r, level, *closing = (float(x) for x in numbers)
    except ValueError:
        raise InputError(f"--target {text!r}: range, level and speed must be numbers") from None
    if not (0.0 < r < 1e4 and math.isfinite(level)) or (closing and not closing[0] >= 0.0):
        raise InputError(f"--target {text!r}: expected a range > 0 m, a finite level, speed >= 0")
    return k, r, level, closing[0] if closing else 0.0


def emulate_fan(
    cfg: LiveConfig,
    targets: Sequence[str] = (),
    *,
    seed: int = 0,
    after_s: float = 3.0,
    duration_s: float | None = None,
    stop: threading.Event | None = None,
    say: Callable[[str], None] = print,
) -> int:
    """Serve emulated Ping2s on the UDP addresses of a ``ping2_fan`` configuration's beams
    until ``stop`` (Ctrl-C in the CLI) or ``duration_s``; returns the profiles sent.

    Targets (:func:`parse_target`) appear ``after_s`` seconds in, so that the avoider's
    background estimate has clean pings first.

    Raises
    ------
    ConfigError
        The configuration is not a Ping2 fan over UDP, or an address is not on this host's
        loopback (the emulator never serves another interface).
    InputError
        A malformed target.
    """
    s = cfg.sonar
    if not isinstance(s, Ping2FanConfig):
        raise ConfigError(f"sonar.driver: the emulator serves a ping2_fan (got {s.driver!r})")
    ports: list[int] = []
    for i, b in enumerate(s.beams):
        host, _, port = (b.udp or "").rpartition(":")
        if b.udp is None or not ipaddress.ip_address(host).is_loopback:
            raise ConfigError(
                f"sonar.beams[{i}].udp: the emulator serves loopback UDP addresses only "
                f"(got {b.udp or b.serial!r})"
            )
        ports.append(int(port))
    names = [b.name for b in s.beams]
    parsed = [parse_target(t, names) for t in targets]
    stop = stop if stop is not None else threading.Event()
    emu = Ping2Emulator(len(ports), seed=seed, ports=ports)
    try:
        served = zip(names, emu.addresses, strict=True)
        say("Ping2 emulator: " + ", ".join(f"{n} on {a}" for n, a in served))
        end = math.inf if duration_s is None else time.monotonic() + duration_s
        if not stop.wait(min(after_s, max(0.0, end - time.monotonic()))):
            for k, r, level, v in parsed:
                emu.inject_target(k, r, level, closing_mps=v)
                say(f"target in beam {names[k]} at {r:g} m, {level:g} dB, closing at {v:g} m/s")
            while not stop.wait(min(0.5, max(0.0, end - time.monotonic()))):
                if time.monotonic() >= end:
                    break
    finally:
        emu.close()
    return sum(emu.profiles_sent)
