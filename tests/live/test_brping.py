"""The Ping-protocol sources: frames found in byte streams, the uint8 → dB calibration,
resampling onto range bins, and the Ping2 fan, Omniscan 450 and Ping360 sources against
emulated devices on 127.0.0.1 (fewbeam.live._emulator)."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
from brping import definitions as d

from fewbeam.live import InputFault, LiveContext, PingIn, build_live_geometry
from fewbeam.live._brping import (
    DeviceClock,
    FanAssembler,
    Omniscan450Source,
    Ping2FanSource,
    Ping360Source,
    ping360_plan,
    ping360_timing,
)
from fewbeam.live._brping_levels import (
    PING2_GAIN_DB,
    counts_to_level_db,
    resample_to_bins,
    tvg_db,
)
from fewbeam.live._brping_protocol import PAYLOADS_OMNISCAN450, PAYLOADS_PING1D, PingFramer, request
from fewbeam.live._config import (
    CalibrationConfig,
    LiveConfig,
    live_config_from_dict,
    load_live_config,
)
from fewbeam.live._emulator import (
    Omniscan450Emulator,
    Ping2Emulator,
    Ping360Emulator,
    frame,
)

pytestmark = pytest.mark.tools

WAIT_S = 10.0  # the longest any test waits for events


# ------------------------------------------------------------------------ helpers
def profile_frame(points: bytes = bytes(range(200)), **fields: object) -> bytes:
    values: dict[str, object] = dict(
        distance=1000,
        confidence=90,
        transmit_duration=200,
        ping_number=7,
        scan_start=0,
        scan_length=20_000,
        gain_setting=3,
        profile_data_length=len(points),
        profile_data=points,
    )
    values.update(fields)
    return frame(d.PING1D_PROFILE, PAYLOADS_PING1D, **values)


class Collector:
    """A thread-safe ``emit`` that keeps every event."""

    def __init__(self) -> None:
        self.events: list[object] = []
        self._cv = threading.Condition()

    def __call__(self, event: object) -> None:
        with self._cv:
            self.events.append(event)
            self._cv.notify_all()

    def pings(self) -> list[PingIn]:
        with self._cv:
            return [e for e in self.events if isinstance(e, PingIn)]

    def faults(self) -> list[InputFault]:
        with self._cv:
            return [e for e in self.events if isinstance(e, InputFault)]

    def wait_for(self, pred: Callable[[], bool], timeout: float = WAIT_S) -> bool:
        deadline = time.monotonic() + timeout
        with self._cv:
            while not pred():
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cv.wait(min(left, 0.1))
        return True


def fan_config(addresses: list[str], **sonar: object) -> LiveConfig:
    names = ("P", "C", "S")
    beams = [
        {
            "name": names[k],
            "azimuth_deg": (k - 1) * 25.0,
            "azimuth_width_deg": 25.0,
            "elevation_width_deg": 25.0,
            "udp": a,
        }
        for k, a in enumerate(addresses)
    ]
    table: dict[str, object] = {
        "driver": "ping2_fan",
        "beams": beams,
        "n_bins": 100,
        "max_range_m": 30.0,
        # generous: a loaded test machine may deliver a profile late (a ping with all
        # three is closed as soon as the third arrives)
        "assemble_s": 0.2,
    }
    table.update(sonar)
    return live_config_from_dict(
        {"live": {"ping_interval_s": 0.05}, "sonar": table, "navigation": {"driver": "none"}}
    )


def context_for(cfg: LiveConfig) -> LiveContext:
    return LiveContext(build_live_geometry(cfg), ("straight", "left", "right"), time.time())


@pytest.fixture
def emulator() -> Iterator[Ping2Emulator]:
    emu = Ping2Emulator(3, seed=3)
    try:
        yield emu
    finally:
        emu.close()


def run_source(
    source: Ping2FanSource | Omniscan450Source | Ping360Source,
    cfg: LiveConfig,
) -> tuple[Collector, Callable[[], None]]:
    sink = Collector()
    source.start(context_for(cfg), sink)
    return sink, source.stop


# ------------------------------------------------------------------------ framing
def test_profile_frame_decoded_from_pieces_of_any_size() -> None:
    raw = profile_frame()
    rng = np.random.default_rng(0)
    for _ in range(20):
        cuts = sorted(rng.choice(np.arange(1, len(raw)), size=5, replace=False).tolist())
        framer = PingFramer(PAYLOADS_PING1D)
        got = []
        for a, b in zip([0, *cuts], [*cuts, len(raw)], strict=True):
            got += framer.feed(raw[a:b], now=0.0)
        assert len(got) == 1
        msg = got[0]
        assert msg.name == "profile"
        assert bytes(msg.profile_data) == bytes(range(200))
        assert (msg.scan_length, msg.gain_setting, msg.ping_number) == (20_000, 3, 7)


def test_truncated_frame_is_a_fault_and_the_next_frame_is_still_read() -> None:
    good = profile_frame(ping_number=8)
    framer = PingFramer(PAYLOADS_PING1D)
    out = framer.feed(profile_frame()[:120] + good, now=0.0)
    kinds = [type(x).__name__ for x in out]
    assert kinds == ["FrameFault", "PingMessage"]
    assert "truncated" in out[0].message
    assert out[1].ping_number == 8


def test_frame_cut_short_and_never_completed_is_reported_when_stale() -> None:
    framer = PingFramer(PAYLOADS_PING1D, stale_s=0.5)
    assert framer.feed(profile_frame()[:100], now=0.0) == []
    assert framer.poll(0.2) == []
    stale = framer.poll(1.0)
    assert len(stale) == 1
    assert "truncated frame: 100 of 236 bytes" in stale[0].message
    assert framer.buffered < 100
    assert [m.name for m in framer.feed(profile_frame(), now=1.1)] == ["profile"]


def test_wrong_checksum_is_a_fault_and_the_next_frame_is_still_read() -> None:
    bad = bytearray(profile_frame())
    bad[-2] ^= 0x01
    framer = PingFramer(PAYLOADS_PING1D)
    out = framer.feed(bytes(bad) + profile_frame(ping_number=9), now=0.0)
    assert [type(x).__name__ for x in out] == ["FrameFault", "PingMessage"]
    assert "checksum" in out[0].message
    assert out[1].ping_number == 9


def test_garbage_unknown_ids_and_bad_lengths_are_faults() -> None:
    framer = PingFramer(PAYLOADS_PING1D)
    out = framer.feed(b"\x00xyz" + request(d.COMMON_PROTOCOL_VERSION), now=0.0)
    assert "4 bytes outside any frame" in out[0].message
    assert out[1].name == "general_request"
    # a Ping360 message is not a Ping1D message
    out = framer.feed(frame(d.PING360_MOTOR_OFF, dict(d.payload_dict_all)), now=0.0)
    assert "not a message of this device" in out[0].message
    # a fixed-length message with the wrong payload length
    short = frame(d.COMMON_ACK, PAYLOADS_PING1D, acked_id=5)
    body = short[:2] + b"\x01\x00" + short[4:9]
    body += (sum(body) & 0xFFFF).to_bytes(2, "little")
    out = framer.feed(body, now=0.0)
    assert "payload of 1 bytes, expected 2" in out[0].message
    # a header declaring an absurd payload
    out = framer.feed(b"BR\xff\xff\x14\x05\x00\x00" + profile_frame(), now=0.0)
    assert "65535-byte payload" in out[0].message
    assert out[-1].name == "profile"


# ---------------------------------------------------------------------- levels
def test_ping2_published_gains_in_db() -> None:
    # 20 log10 of 0.6, 1.8, 5.5, 12.9, 30.2, 66.1, 144 (hand-computed)
    expected = [-4.437, 5.105, 14.807, 22.212, 29.600, 36.404, 43.167]
    assert list(PING2_GAIN_DB) == pytest.approx(expected, abs=1e-3)


def test_counts_to_level_hand_computed() -> None:
    cal = CalibrationConfig(
        db_per_count=0.5, offset_db=120.0, tvg="20log", absorption_db_per_km=50.0
    )
    # 0.5*200 + 120 - 22.212 (gain 3) - (20 log10 10 + 2*0.05*10) = 176.788
    level = counts_to_level_db([200], [10.0], cal, gain_setting=3, gain_db=PING2_GAIN_DB)
    assert level[0] == pytest.approx(100.0 + 120.0 - 22.21179 - 21.0, abs=1e-4)
    # the configuration's own gain table wins over the default
    own = CalibrationConfig(gain_db=(0.0, 6.0))
    assert counts_to_level_db([10], [3.0], own, gain_setting=1, gain_db=PING2_GAIN_DB)[0] == -1.0
    # without a gain table nothing is removed; without a gain index neither
    assert counts_to_level_db([10], [3.0], CalibrationConfig(), gain_setting=5)[0] == 5.0
    assert counts_to_level_db([10], [3.0], own)[0] == 5.0
    # 40 log R below 1 m adds nothing but absorption
    cal40 = CalibrationConfig(db_per_count=1.0, tvg="40log", absorption_db_per_km=1000.0)
    assert counts_to_level_db([0, 0], [0.5, 100.0], cal40).tolist() == [-1.0, -280.0]
    assert tvg_db([2.0], CalibrationConfig(tvg="none", absorption_db_per_km=9.0)).tolist() == [0]


def test_gain_change_is_undone_by_the_gain_table() -> None:
    # the same echo seen at gain 2 and gain 5: counts differ by the gain step / 0.5 dB
    cal = CalibrationConfig()
    received = 40.0
    levels = []
    for g in (2, 5):
        count = round((received + PING2_GAIN_DB[g]) / 0.5)
        levels.append(
            counts_to_level_db([count], [5.0], cal, gain_setting=g, gain_db=PING2_GAIN_DB)[0]
        )
    assert levels[0] == pytest.approx(levels[1], abs=0.5)


def test_gain_index_outside_the_table_is_an_error() -> None:
    with pytest.raises(ValueError, match="gain setting 7 has no entry in gain_db"):
        counts_to_level_db([1], [1.0], CalibrationConfig(), gain_setting=7, gain_db=PING2_GAIN_DB)


def test_resample_power_mean_and_window() -> None:
    edges = np.linspace(0.0, 10.0, 6)  # 2 m bins
    # 10 samples over 2..8 m, 0.6 m each: centres 2.3, 2.9, ..., 7.7
    lv = np.array([0.0, 10.0, 20.0, 20.0, 20.0, 0.0, 0.0, 0.0, 0.0, 3.0])
    out = resample_to_bins(lv, 2.0, 6.0, edges)
    assert math.isnan(out[0])  # (0, 2]: outside the window
    assert out[1] == pytest.approx(10 * math.log10((1 + 10 + 100) / 3))  # 2.3, 2.9, 3.5
    assert out[2] == pytest.approx(10 * math.log10((100 + 100 + 1 + 1) / 4))  # 4.1 ... 5.9
    assert out[3] == pytest.approx(10 * math.log10((1 + 1 + 10**0.3) / 3))  # 6.5, 7.1, 7.7
    assert math.isnan(out[4])  # centre 9 m is beyond the window's 8 m


def test_resample_bins_finer_than_samples_take_the_covering_sample() -> None:
    edges = np.linspace(0.0, 4.0, 9)  # 0.5 m bins
    out = resample_to_bins([1.0, 2.0], 0.0, 4.0, edges)  # samples cover [0,2), [2,4)
    assert out.tolist() == pytest.approx([1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 2.0])


def test_fan_assembler_second_row_of_a_beam_starts_the_next_ping() -> None:
    a = FanAssembler(3, 2, window_s=1.0)
    assert a.add(0, np.zeros(2), unix_s=1.0, mono_s=1.0) == []
    done = a.add(0, np.ones(2), unix_s=1.1, mono_s=1.1)
    assert len(done) == 1
    assert done[0][0] == 1.0
    assert np.isnan(done[0][1][1:]).all()
    assert a.deadline == pytest.approx(2.1)


def test_device_clock_follows_the_least_delayed_stamp_and_restarts() -> None:
    clock = DeviceClock(slack_s=2.0)
    assert clock.unix_s(1000, 100.3) == pytest.approx(100.3)  # offset 99.3
    assert clock.unix_s(2000, 101.1) == pytest.approx(101.1)  # less delay: offset 99.1
    assert clock.unix_s(3000, 102.5) == pytest.approx(102.1)  # more delay: offset kept
    assert clock.unix_s(500, 200.0) == pytest.approx(200.0)  # stamps went back: restart
    assert clock.unix_s(600, 210.0) == pytest.approx(210.0)  # 9.9 s late: re-anchored


# --------------------------------------------------------------------- Ping2 fan
def test_fan_of_three_emulated_devices_gives_pings_with_the_target_in_its_beam(
    emulator: Ping2Emulator,
) -> None:
    emulator.inject_target(2, range_m=15.0, level_db=45.0)
    cfg = fan_config(emulator.addresses)
    geometry = build_live_geometry(cfg)
    source = Ping2FanSource(cfg.sonar, geometry)  # type: ignore[arg-type]
    sink, stop = run_source(source, cfg)
    try:
        assert sink.wait_for(lambda: len(sink.pings()) >= 12), sink.faults()
    finally:
        stop()
    pings = sink.pings()
    assert all(p.level_db.shape == (3, 100) for p in pings)
    assert all(p.source == "ping2_fan" for p in pings)
    complete = [p for p in pings if np.isfinite(p.level_db).all()]
    assert len(complete) >= 10
    t = np.array([p.t_s for p in pings])
    assert (np.diff(t) > 0).all()
    levels = np.stack([p.level_db for p in complete])
    centres = geometry.bin_centres_m
    at_target = np.abs(centres - 15.0) < 0.5
    elsewhere = (centres > 5.0) & (np.abs(centres - 15.0) > 2.0)
    target_row = levels[:, 2, :][:, at_target].max(axis=1)
    other_rows = levels[:, :2, :][:, :, at_target].max(axis=2)
    assert (target_row > other_rows.max(axis=1) + 10.0).all()
    assert np.median(levels[:, 2, :][:, elsewhere]) < np.median(target_row) - 15.0
    # the handshake the real protocol asks for went to every device
    for k in range(3):
        got = emulator.received[k]
        assert got[0] == d.COMMON_GENERAL_REQUEST
        for mid in (
            d.PING1D_SET_MODE_AUTO,
            d.PING1D_SET_RANGE,
            d.PING1D_SET_GAIN_SETTING,
            d.PING1D_SET_PING_INTERVAL,
            d.PING1D_SET_SPEED_OF_SOUND,
        ):
            assert mid in got
        assert emulator.state[k].scan_length == 30_000
        assert emulator.state[k].mode_auto == 0
    assert not [f for f in sink.faults() if "refused" in f.message]


def test_device_that_goes_silent_gets_a_nan_row_and_a_fault(emulator: Ping2Emulator) -> None:
    cfg = fan_config(emulator.addresses)
    source = Ping2FanSource(cfg.sonar, build_live_geometry(cfg))  # type: ignore[arg-type]
    sink, stop = run_source(source, cfg)
    try:
        assert sink.wait_for(lambda: len(sink.pings()) >= 3)
        emulator.set_silent(1)
        n = len(sink.pings())
        assert sink.wait_for(
            lambda: (
                any("no profile" in f.message for f in sink.faults())
                and len(sink.pings()) >= n + 25
            )
        )
    finally:
        stop()
    late = sink.pings()[-5:]
    for p in late:
        assert np.isnan(p.level_db[1]).all()
        assert np.isfinite(p.level_db[[0, 2]]).all()
    (fault,) = [f for f in sink.faults() if "no profile" in f.message]
    assert "beam C" in fault.message


def test_corrupted_frames_over_udp_are_faults_and_pinging_goes_on(
    emulator: Ping2Emulator,
) -> None:
    cfg = fan_config(emulator.addresses)
    source = Ping2FanSource(cfg.sonar, build_live_geometry(cfg))  # type: ignore[arg-type]
    sink, stop = run_source(source, cfg)
    try:
        assert sink.wait_for(lambda: len(sink.pings()) >= 3)
        emulator.corrupt_next(0, "checksum")
        assert sink.wait_for(lambda: any("checksum" in f.message for f in sink.faults()))
        emulator.corrupt_next(2, "truncate")
        assert sink.wait_for(lambda: len(sink.faults()) >= 2)
        emulator.send_raw(1, profile_frame(profile_data_length=150, ping_number=10**6))
        assert sink.wait_for(lambda: any("profile_data_length" in f.message for f in sink.faults()))
        n = len(sink.pings())
        assert sink.wait_for(lambda: len(sink.pings()) >= n + 5)
    finally:
        stop()
    messages = [f.message for f in sink.faults()]
    assert any("beam P" in m and "checksum" in m for m in messages)
    assert any("beam S" in m for m in messages)
    assert all(f.source == "ping2_fan" for f in sink.faults())


def test_continuous_trigger_streams_and_stops(emulator: Ping2Emulator) -> None:
    cfg = fan_config(emulator.addresses, trigger="continuous", gain_setting="auto")
    source = Ping2FanSource(cfg.sonar, build_live_geometry(cfg))  # type: ignore[arg-type]
    sink, stop = run_source(source, cfg)
    try:
        assert sink.wait_for(lambda: len(sink.pings()) >= 5)
    finally:
        stop()
    for k in range(3):
        assert d.PING1D_CONTINUOUS_START in emulator.received[k]
        assert emulator.state[k].mode_auto == 1
        assert d.PING1D_SET_RANGE not in emulator.received[k]
    assert emulator.wait_received(d.PING1D_CONTINUOUS_STOP, timeout=WAIT_S)
    # the emulator's default window is 0-30 m: the geometry's 30 m is covered
    assert any(np.isfinite(p.level_db).all() for p in sink.pings()[-5:])


def test_unreachable_serial_port_is_reported_not_raised(tmp_path: Path) -> None:
    cfg = live_config_from_dict(
        {
            "live": {"ping_interval_s": 0.05},
            "sonar": {
                "driver": "ping2_fan",
                "beams": [
                    {
                        "name": "C",
                        "azimuth_width_deg": 25.0,
                        "elevation_width_deg": 25.0,
                        "serial": str(tmp_path / "no-such-port"),
                    }
                ],
            },
        }
    )
    source = Ping2FanSource(cfg.sonar, build_live_geometry(cfg))  # type: ignore[arg-type]
    sink, stop = run_source(source, cfg)
    try:
        assert sink.wait_for(lambda: bool(sink.faults()))
    finally:
        stop()
    assert "cannot open" in sink.faults()[0].message


def test_shipped_ping2_fan_config_builds_a_source() -> None:
    path = Path(__file__).parents[2] / "src" / "fewbeam" / "data" / "live" / "ping2_fan.toml"
    cfg = load_live_config(path)
    geometry = build_live_geometry(cfg)
    source = Ping2FanSource(cfg.sonar, geometry)  # type: ignore[arg-type]
    assert source.name == "ping2_fan"
    assert geometry.n_beams == len(cfg.sonar.beams)  # type: ignore[union-attr]
    for b in cfg.sonar.beams:  # type: ignore[union-attr]
        assert b.udp is not None
        assert b.udp.startswith("127.0.0.1:")


# -------------------------------------------------------------------- Omniscan 450
def omniscan_config(address: str) -> LiveConfig:
    return live_config_from_dict(
        {
            "live": {"ping_interval_s": 0.05},
            "sonar": {
                "driver": "omniscan450",
                "udp": address,
                "n_bins": 80,
                "max_range_m": 20.0,
                "num_results": 400,
                "gain_index": 2,
                "beams": [{"name": "C", "azimuth_width_deg": 30.0, "elevation_width_deg": 30.0}],
            },
        }
    )


def test_omniscan_profiles_become_single_beam_pings_with_the_target() -> None:
    emu = Omniscan450Emulator(seed=5)
    emu.targets.append((12.0, 55.0))
    cfg = omniscan_config(emu.address)
    geometry = build_live_geometry(cfg)
    source = Omniscan450Source(cfg.sonar, geometry)  # type: ignore[arg-type]
    sink, stop = run_source(source, cfg)
    try:
        assert sink.wait_for(lambda: len(sink.pings()) >= 5), sink.faults()
        bad = frame(
            d.OMNISCAN450_OS_MONO_PROFILE,
            PAYLOADS_OMNISCAN450,
            num_results=10,
            length_mm=20_000,
            max_pwr_db=80.0,
            min_pwr_db=0.0,
            pwr_results=bytes(12),
        )
        emu.send_raw(0, bad)
        assert sink.wait_for(lambda: any("num_results" in f.message for f in sink.faults()))
        other = frame(
            d.OMNISCAN450_OS_MONO_PROFILE,
            PAYLOADS_OMNISCAN450,
            num_results=2,
            length_mm=20_000,
            channel_number=1,
            max_pwr_db=80.0,
            min_pwr_db=0.0,
            pwr_results=bytes(4),
        )
        emu.send_raw(0, other)
        assert sink.wait_for(lambda: any("channel 1" in f.message for f in sink.faults()))
    finally:
        stop()
        # The stop's "enable 0" is a datagram: let the emulator's thread read it (bounded).
        deadline = time.monotonic() + 5.0
        while emu.enabled and time.monotonic() < deadline:
            time.sleep(0.01)
        emu.close()
    assert emu.params["length_mm"] == 20_000
    assert emu.params["num_results"] == 400
    assert emu.params["gain_index"] == 2
    assert not emu.enabled  # stop sent enable 0
    pings = sink.pings()
    assert all(p.level_db.shape == (1, 80) for p in pings)
    lv = np.stack([p.level_db[0] for p in pings])
    assert np.isfinite(lv).all()
    centres = geometry.bin_centres_m
    near = np.abs(centres - 12.0) < 0.3
    assert (lv[:, near].max(axis=1) > np.median(lv[:, centres > 5.0], axis=1) + 15.0).all()
    t = np.array([p.t_s for p in pings])
    assert (np.diff(t) > 0).all()


# ------------------------------------------------------------------------- Ping360
def ping360_config(address: str) -> LiveConfig:
    beams = [
        {"name": n, "azimuth_deg": a, "azimuth_width_deg": 18.0, "elevation_width_deg": 20.0}
        for n, a in (("P", -18.0), ("C", 0.0), ("S", 18.0))
    ]
    return live_config_from_dict(
        {
            "live": {"ping_interval_s": 0.5},
            "sonar": {
                "driver": "ping360",
                "udp": address,
                "n_bins": 50,
                "max_range_m": 8.0,
                "step_grad": 5,
                "head_zero_grad": 100,
                "angle_timeout_s": 1.0,
                "beams": beams,
            },
        }
    )


def test_ping360_plan_and_timing() -> None:
    cfg = ping360_config("127.0.0.1:9")
    plan = ping360_plan(cfg.sonar)  # type: ignore[arg-type]
    # 18 deg = 20 grad wide beams at step 5: offsets -10, -5, 0, +5 grad around 80, 100, 120
    assert [a for a, _ in plan] == [70, 75, 80, 85, 90, 95, 100, 105, 110, 115, 120, 125]
    assert [b for _, b in plan] == [(0,)] * 4 + [(1,)] * 4 + [(2,)] * 4
    n, period, tx = ping360_timing(8.0, 1500.0, 50)
    assert n == 200
    assert period == round(2 * 8.0 / (200 * 1500.0 * 25e-9))
    assert 5 <= tx <= 500


def test_ping360_sweeps_the_sector_and_finds_the_target_in_its_beam() -> None:
    emu = Ping360Emulator(seed=2)
    emu.targets.append((120, 5.0, 55.0))  # the starboard beam's centre
    cfg = ping360_config(emu.address)
    geometry = build_live_geometry(cfg)
    source = Ping360Source(cfg.sonar, geometry)  # type: ignore[arg-type]
    sink, stop = run_source(source, cfg)
    try:
        assert sink.wait_for(lambda: len(sink.pings()) >= 3), sink.faults()
    finally:
        stop()
        emu.close()
    plan = [a for a, _ in source.plan]
    assert emu.angles[: len(plan)] == plan
    assert emu.angles[len(plan) : 2 * len(plan)] == plan[::-1]
    pings = sink.pings()
    assert all(p.level_db.shape == (3, 50) for p in pings)
    centres = geometry.bin_centres_m
    near = np.abs(centres - 5.0) < 0.2
    for p in pings:
        assert np.isfinite(p.level_db).all()
        assert p.level_db[2, near].max() > p.level_db[:2, near].max() + 10.0
    assert not sink.faults()


def test_ping360_angle_without_answer_is_skipped_and_reported() -> None:
    emu = Ping360Emulator(seed=2)
    cfg = ping360_config(emu.address)
    cfg = cfg.model_copy(update={"sonar": cfg.sonar.model_copy(update={"angle_timeout_s": 0.2})})
    source = Ping360Source(cfg.sonar, build_live_geometry(cfg))  # type: ignore[arg-type]
    sink, stop = run_source(source, cfg)
    try:
        assert sink.wait_for(lambda: len(sink.pings()) >= 1)
        emu.set_silent(0)
        assert sink.wait_for(lambda: any("no device_data" in f.message for f in sink.faults()))
    finally:
        stop()
        emu.close()


# ---------------------------------------------------------------------- serial
def test_ping2_over_a_serial_port() -> None:
    """A pseudo-terminal stands in for the serial cable: the source opens its end with
    pyserial; the test answers on the other like a Ping2 (frames from brping)."""
    import os
    import select

    from brping.pingmessage import PingParser

    master, slave = os.openpty()
    path = os.ttyname(slave)
    stop = threading.Event()

    def device() -> None:
        parser = PingParser(PAYLOADS_PING1D)
        number = 0
        while not stop.is_set():
            ready, _, _ = select.select([master], [], [], 0.05)
            if not ready:
                continue
            try:
                data = os.read(master, 4096)
            except OSError:
                return
            for byte in data:
                if parser.parse_byte(byte) != PingParser.NEW_MESSAGE:
                    continue
                msg = parser.rx_msg
                if msg.message_id != d.COMMON_GENERAL_REQUEST:
                    continue
                if msg.requested_id == d.COMMON_PROTOCOL_VERSION:
                    os.write(
                        master, frame(d.COMMON_PROTOCOL_VERSION, PAYLOADS_PING1D, version_major=1)
                    )
                elif msg.requested_id == d.PING1D_PROFILE:
                    number += 1
                    os.write(master, profile_frame(bytes([40] * 200), ping_number=number))

    cfg = live_config_from_dict(
        {
            "live": {"ping_interval_s": 0.05},
            "sonar": {
                "driver": "ping2_fan",
                "n_bins": 50,
                "max_range_m": 20.0,
                "beams": [
                    {
                        "name": "C",
                        "azimuth_width_deg": 25.0,
                        "elevation_width_deg": 25.0,
                        "serial": path,
                        "baudrate": 115200,
                    }
                ],
            },
        }
    )
    thread = threading.Thread(target=device, daemon=True)
    thread.start()
    source = Ping2FanSource(cfg.sonar, build_live_geometry(cfg))  # type: ignore[arg-type]
    sink, stop_source = run_source(source, cfg)
    try:
        assert sink.wait_for(lambda: len(sink.pings()) >= 3), sink.faults()
    finally:
        stop_source()
        stop.set()
        thread.join(timeout=5.0)
        os.close(master)
        os.close(slave)
    p = sink.pings()[-1]
    # count 40 at 0.5 dB, gain 3 removed: 20 - 22.212 dB everywhere in the 0-20 m window
    assert p.level_db.shape == (1, 50)
    assert np.allclose(p.level_db, 20.0 - PING2_GAIN_DB[3])
