"""ROS 2 over cyclonedds: CDR bytes equal rosbags', sources and sink on loopback, rclpy partner.

Every DDS participant here uses the loopback-only configuration of
:mod:`fewbeam.live._ros2_dds` on a domain id unique to this test process; the rclpy partner
(Fast DDS) is confined to 127.0.0.1 by a Fast DDS profile (UDPv4 on 127.0.0.1 only, no
built-in transports, the host as the only initial peer). Every wait has a deadline.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from fewbeam import SonarGeometry
from fewbeam.avoider import Avoider
from fewbeam.io._bag_export import body_to_sonar
from fewbeam.io._rosmsgs import typestore
from fewbeam.live import _ros2_types as msgs
from fewbeam.live._config import (
    CalibrationConfig,
    Ros2NavConfig,
    Ros2SinkConfig,
    Ros2SonarConfig,
)
from fewbeam.live._ros2 import (
    Ros2NavSource,
    Ros2Sink,
    Ros2SonarSource,
    nav_from_odometry,
    ping_from_image,
)
from fewbeam.live._ros2_dds import (
    DomainLease,
    cyclonedds_config_xml,
    dds_topic_name,
    reader_qos,
    writer_qos,
)
from fewbeam.live._types import Event, InputFault, LiveContext, LiveFlag, LiveOutput, NavIn, PingIn
from fewbeam.sonar import Ping
from fewbeam.vehicle import Setpoints

pytestmark = pytest.mark.tools

REPO = Path(__file__).resolve().parents[2]
PARTNER = Path(__file__).with_name("ros2_partner.py")
#: Domain ids unique to this process (other test processes on the host use others).
DOMAIN = 100 + os.getpid() % 60
WAIT_S = 5.0

BEAMS = [
    {"name": n, "azimuth_deg": az, "azimuth_width_deg": 15.0, "elevation_width_deg": 12.0}
    for n, az in (("P", -15.0), ("C", 0.0), ("S", 15.0))
]


def _sonar_cfg(domain: int, **kw: Any) -> Ros2SonarConfig:
    return Ros2SonarConfig.model_validate(
        {"driver": "ros2", "domain_id": domain, "n_bins": 40, "max_range_m": 50.0, "beams": BEAMS}
        | kw
    )


def _geometry(cfg: Ros2SonarConfig) -> SonarGeometry:
    from fewbeam.live._config import LiveConfig, build_live_geometry

    return build_live_geometry(LiveConfig.model_validate({"sonar": cfg.model_dump()}))


def _wait(cond: Callable[[], bool], poke: Callable[[], None] | None = None) -> bool:
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        if poke is not None:
            poke()
        if cond():
            return True
        time.sleep(0.02)
    return cond()


def _image(
    geom: SonarGeometry,
    level_db: np.ndarray,
    perm: np.ndarray,
    stamp: tuple[int, int],
    dtype: str = "<f4",
    code: int = 8,
) -> msgs.ProjectedSonarImage:
    """An image with the beams in the order ``perm`` (range-major data), as a driver sends."""
    dirs = body_to_sonar(geom.beam_unit_vectors_body)[perm]
    data = np.ascontiguousarray(level_db[perm].T.astype(dtype)).tobytes()
    return msgs.ProjectedSonarImage(
        header=msgs.Header(msgs.Time(*stamp), "sonar"),
        ping_info=msgs.PingInfo(400e3, 1500.0, [0.2] * geom.n_beams, [0.2] * geom.n_beams),
        beam_directions=[msgs.Vector3(*map(float, d)) for d in dirs],
        ranges=[float(r) for r in geom.bin_centres_m],
        image=msgs.SonarImageData(False, code, geom.n_beams, data),  # type: ignore[arg-type]
    )


# ------------------------------------------------------------ bytes equal to rosbags
def _rosbags_equivalents() -> list[tuple[str, Any, Any]]:
    st = typestore()
    R = st.types
    hdr = R["std_msgs/msg/Header"](
        stamp=R["builtin_interfaces/msg/Time"](sec=12, nanosec=345), frame_id="base_link_frd"
    )
    h = msgs.Header(msgs.Time(12, 345), "base_link_frd")
    f4 = np.array([0.5, 1.5, 2.5], dtype=np.float32)
    img_bytes = bytes(range(24))
    image = (
        "marine_acoustic_msgs/msg/ProjectedSonarImage",
        msgs.ProjectedSonarImage(
            h,
            msgs.PingInfo(400e3, 1500.0, [0.25, 0.5], [0.125]),
            [msgs.Vector3(1.0, 2.0, 3.0), msgs.Vector3(-1.0, 0.5, 0.25)],
            [float(x) for x in f4],
            msgs.SonarImageData(False, 3, 2, img_bytes),  # type: ignore[arg-type]
        ),
        R["marine_acoustic_msgs/msg/ProjectedSonarImage"](
            header=hdr,
            ping_info=R["marine_acoustic_msgs/msg/PingInfo"](
                frequency=400e3,
                sound_speed=1500.0,
                tx_beamwidths=np.array([0.25, 0.5], dtype=np.float32),
                rx_beamwidths=np.array([0.125], dtype=np.float32),
            ),
            beam_directions=[
                R["geometry_msgs/msg/Vector3"](x=1.0, y=2.0, z=3.0),
                R["geometry_msgs/msg/Vector3"](x=-1.0, y=0.5, z=0.25),
            ],
            ranges=f4,
            image=R["marine_acoustic_msgs/msg/SonarImageData"](
                is_bigendian=False,
                dtype=3,
                beam_count=2,
                data=np.frombuffer(img_bytes, dtype=np.uint8),
            ),
        ),
    )
    cov = [float(i) for i in range(36)]
    odom = (
        "nav_msgs/msg/Odometry",
        msgs.Odometry(
            h,
            "base_link",
            msgs.PoseWithCovariance(
                msgs.Pose(msgs.Point(1.0, 2.0, 3.0), msgs.Quaternion(0.1, 0.2, 0.3, 0.9)), cov
            ),
            msgs.TwistWithCovariance(
                msgs.Twist(msgs.Vector3(1.5, 0.1, -0.1), msgs.Vector3(0.0, 0.01, 0.2)), cov[::-1]
            ),
        ),
        R["nav_msgs/msg/Odometry"](
            header=hdr,
            child_frame_id="base_link",
            pose=R["geometry_msgs/msg/PoseWithCovariance"](
                pose=R["geometry_msgs/msg/Pose"](
                    position=R["geometry_msgs/msg/Point"](x=1.0, y=2.0, z=3.0),
                    orientation=R["geometry_msgs/msg/Quaternion"](x=0.1, y=0.2, z=0.3, w=0.9),
                ),
                covariance=np.array(cov),
            ),
            twist=R["geometry_msgs/msg/TwistWithCovariance"](
                twist=R["geometry_msgs/msg/Twist"](
                    linear=R["geometry_msgs/msg/Vector3"](x=1.5, y=0.1, z=-0.1),
                    angular=R["geometry_msgs/msg/Vector3"](x=0.0, y=0.01, z=0.2),
                ),
                covariance=np.array(cov[::-1]),
            ),
        ),
    )
    decision = (
        "fewbeam_msgs/msg/AvoidanceDecision",
        msgs.AvoidanceDecision(
            h, "port", "port", True, ["straight", "port"], [0.25, 0.01], [3.0, 1.0], 5
        ),
        R["fewbeam_msgs/msg/AvoidanceDecision"](
            header=hdr,
            action="port",
            best_action="port",
            takeover=True,
            action_names=["straight", "port"],
            collision_probability=np.array([0.25, 0.01]),
            expected_loss=np.array([3.0, 1.0]),
            health=5,
        ),
    )
    diag = (
        "diagnostic_msgs/msg/DiagnosticArray",
        msgs.DiagnosticArray(
            h,
            [
                msgs.DiagnosticStatus(
                    1, "fewbeam: t", "late", "fewbeam", [msgs.KeyValue("LATE", "true")]
                )
            ],
        ),
        R["diagnostic_msgs/msg/DiagnosticArray"](
            header=hdr,
            status=[
                R["diagnostic_msgs/msg/DiagnosticStatus"](
                    level=1,
                    name="fewbeam: t",
                    message="late",
                    hardware_id="fewbeam",
                    values=[R["diagnostic_msgs/msg/KeyValue"](key="LATE", value="true")],
                )
            ],
        ),
    )
    f64 = ("std_msgs/msg/Float64", msgs.Float64(-0.75), R["std_msgs/msg/Float64"](data=-0.75))
    boolean = ("std_msgs/msg/Bool", msgs.Bool(True), R["std_msgs/msg/Bool"](data=True))
    return [image, odom, decision, diag, f64, boolean]


@pytest.mark.parametrize("case", _rosbags_equivalents(), ids=lambda c: c[0])
def test_cdr_bytes_equal_rosbags(case: tuple[str, Any, Any]) -> None:
    name, ours, theirs = case
    st = typestore()
    assert msgs.ros_type_name(type(ours).__idl_typename__) == name
    ours_bytes = ours.serialize(use_version_2=False)
    assert ours_bytes == bytes(st.serialize_cdr(theirs, name))
    back = type(ours).deserialize(bytes(st.serialize_cdr(theirs, name)))
    assert back.serialize(use_version_2=False) == ours_bytes


# ------------------------------------------------------------------------ DDS set-up
def test_config_is_loopback_only_and_accepted() -> None:
    xml = cyclonedds_config_xml("127.0.0.1")
    assert '<NetworkInterface address="127.0.0.1"/>' in xml
    assert "<AllowMulticast>false</AllowMulticast>" in xml
    assert '<Peer address="127.0.0.1"/>' in xml
    assert "<IgnoreTypeInformation>1.15</IgnoreTypeInformation>" in xml
    assert "<ParticipantIndex>auto</ParticipantIndex>" in xml
    a = DomainLease(DOMAIN + 60, "127.0.0.1", "a")
    b = DomainLease(DOMAIN + 60, "127.0.0.1", "b")  # shares the domain
    try:
        from fewbeam.errors import ConfigError

        with pytest.raises(ConfigError, match=r"already used on host 127\.0\.0\.1"):
            DomainLease(DOMAIN + 60, "::1", "c")
    finally:
        a.release()
        b.release()
        a.release()  # idempotent
    assert dds_topic_name("/fewbeam/decision") == "rt/fewbeam/decision"


# ----------------------------------------------------------------------------- pings
def _order_for(geom: SonarGeometry, tol: float = 1e-3) -> Callable[..., Any]:
    from fewbeam.live._ros2 import _BeamOrder

    return _BeamOrder(geom, tol, "/t")


def test_ping_reordered_to_the_geometry() -> None:
    cfg = _sonar_cfg(DOMAIN)
    geom = _geometry(cfg)
    rng = np.random.default_rng(3)
    level = rng.normal(70.0, 5.0, (geom.n_beams, geom.n_bins))
    perm = np.array([2, 0, 1])
    t, out = ping_from_image(
        _image(geom, level, perm, (100, 500_000_000)),
        _order_for(geom),
        "range-major",
        CalibrationConfig(),
    )
    assert t == 100.5
    np.testing.assert_array_equal(out, level.astype(np.float32).astype(np.float64))


def test_counts_are_calibrated() -> None:
    cfg = _sonar_cfg(DOMAIN)
    geom = _geometry(cfg)
    counts = np.arange(geom.n_beams * geom.n_bins, dtype=np.float64).reshape(geom.n_beams, -1) % 256
    cal = CalibrationConfig(db_per_count=0.5, offset_db=100.0, tvg="20log")
    _, out = ping_from_image(
        _image(geom, counts, np.arange(3), (1, 0), dtype="u1", code=0),
        _order_for(geom),
        "range-major",
        cal,
    )
    expected = 0.5 * counts + 100.0 - 20.0 * np.log10(geom.bin_centres_m)
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-9)


def _bad(geom: SonarGeometry, what: str) -> msgs.ProjectedSonarImage:
    level = np.full((geom.n_beams, geom.n_bins), 60.0)
    m = _image(geom, level, np.arange(geom.n_beams), (5, 0))
    if what == "beam count":
        m.image.beam_count = 2
    elif what == "NaN direction":
        m.beam_directions[1] = msgs.Vector3(math.nan, 0.0, 1.0)
    elif what == "dtype":
        m.image.dtype = 12
    elif what == "truncated":
        m.image.data = bytes(m.image.data)[:-7]  # type: ignore[assignment]
    elif what == "ranges":
        m.ranges = [r * 1.1 for r in m.ranges]
    elif what == "too few beams":
        m.beam_directions = m.beam_directions[:2]
        m.image.beam_count = 2
        m.image.data = bytes(m.image.data)[: 2 * geom.n_bins * 4]  # type: ignore[assignment]
    return m


@pytest.mark.parametrize(
    ("what", "match"),
    [
        ("beam count", "beam_count 2 differs from the 3 beam directions"),
        ("NaN direction", "beam direction is NaN"),
        ("dtype", "unknown image dtype code 12"),
        ("truncated", "image data has 473 bytes, expected 3 beams x 40 bins x 4 bytes"),
        ("ranges", "bin centres differ from the geometry's"),
        ("too few beams", "has 2 beams, the geometry 3"),
    ],
)
def test_bad_images_are_rejected(what: str, match: str) -> None:
    geom = _geometry(_sonar_cfg(DOMAIN))
    with pytest.raises(ValueError, match=match):
        ping_from_image(_bad(geom, what), _order_for(geom), "range-major", CalibrationConfig())


def test_sonar_source_over_dds() -> None:
    """A writer on loopback → Ros2SonarSource → PingIn on the run clock; a bad one → fault."""
    domain = DOMAIN + 1
    cfg = _sonar_cfg(domain, topic="/t/sonar")
    geom = _geometry(cfg)
    epoch = 1_800_000_000.0
    ctx = LiveContext(geom, ("straight",), epoch)
    events: list[Event] = []
    src = Ros2SonarSource(cfg, geom)
    lease = DomainLease(domain, "127.0.0.1", "test writer")
    try:
        src.start(ctx, events.append)
        from cyclonedds.pub import DataWriter
        from cyclonedds.topic import Topic

        p = lease.participant
        w = DataWriter(p, Topic(p, "rt/t/sonar", msgs.ProjectedSonarImage), qos=writer_qos())
        level = np.random.default_rng(1).normal(65.0, 4.0, (geom.n_beams, geom.n_bins))
        good = _image(geom, level, np.array([1, 2, 0]), (int(epoch) + 3, 250_000_000))
        assert _wait(lambda: any(isinstance(e, PingIn) for e in events), lambda: w.write(good))
        w.write(_bad(geom, "beam count"))
        assert _wait(lambda: any(isinstance(e, InputFault) for e in events))
    finally:
        src.stop()
        src.stop()
        lease.release()
    ping = next(e for e in events if isinstance(e, PingIn))
    assert ping.t_s == pytest.approx(3.25, abs=1e-6)
    assert ping.source == "ros2 sonar /t/sonar"
    np.testing.assert_array_equal(ping.level_db, level.astype(np.float32).astype(np.float64))
    fault = next(e for e in events if isinstance(e, InputFault))
    assert "/t/sonar: image.beam_count 2 differs" in fault.message


# -------------------------------------------------------------------------- odometry
def test_odometry_enu_to_ned() -> None:
    yaw_enu = math.radians(30.0)  # 30 deg left of east = heading 60 deg
    q = (0.0, 0.0, math.sin(yaw_enu / 2), math.cos(yaw_enu / 2))
    cov = [0.0] * 36
    cov[0], cov[35] = 0.04, 0.0009
    m = msgs.Odometry(
        msgs.Header(msgs.Time(10, 0), "odom"),
        "base_link",
        msgs.PoseWithCovariance(msgs.Pose(msgs.Point(5.0, 7.0, -2.0), msgs.Quaternion(*q))),
        msgs.TwistWithCovariance(
            msgs.Twist(msgs.Vector3(1.2, 0.1, 0.05), msgs.Vector3(0.0, 0.02, 0.1)), cov
        ),
    )
    n = nav_from_odometry(m, "auto", lambda t: t - 4.0)
    assert n.nav.t_s == 6.0
    assert (n.north_m, n.east_m, n.nav.depth_m) == (7.0, 5.0, 2.0)
    assert n.nav.heading_rad == pytest.approx(math.radians(60.0))
    assert (n.nav.speed_mps, n.nav.sway_mps, n.nav.heave_mps) == (1.2, -0.1, -0.05)
    assert n.nav.yaw_rate_rps == -0.1  # FLU z up, left turn positive -> FRD starboard
    assert n.nav.pitch_rate_rps == -0.02
    assert n.nav.speed_std_mps == pytest.approx(0.2)
    assert n.nav.yaw_rate_std_rps == pytest.approx(0.03)
    m.pose.covariance[0] = -1.0  # x unknown
    m.twist.twist.linear.x = math.inf
    with pytest.raises(ValueError, match="speed_mps"):
        nav_from_odometry(m, "enu", lambda t: t)


def test_nav_source_over_dds() -> None:
    """An Odometry writer on loopback → Ros2NavSource → NavIn; a writer leaving is no event."""
    domain = DOMAIN + 5
    epoch = 1_800_000_000.0
    ctx = LiveContext(SonarGeometry.paper_9beam(), (), epoch)
    events: list[Event] = []
    src = Ros2NavSource(Ros2NavConfig(driver="ros2", domain_id=domain, topic="/t/odom"))
    lease = DomainLease(domain, "127.0.0.1", "test writer")
    try:
        src.start(ctx, events.append)
        from cyclonedds.pub import DataWriter
        from cyclonedds.topic import Topic

        p = lease.participant
        w = DataWriter(p, Topic(p, "rt/t/odom", msgs.Odometry), qos=writer_qos())
        m = msgs.Odometry(
            msgs.Header(msgs.Time(int(epoch) + 2, 0), "map_ned"),
            "base_link_frd",
            msgs.PoseWithCovariance(msgs.Pose(msgs.Point(3.0, 4.0, 5.0))),
            msgs.TwistWithCovariance(msgs.Twist(msgs.Vector3(1.5, 0.0, 0.0))),
        )
        assert _wait(lambda: bool(events), lambda: w.write(m))
        w.__del__()  # the writer leaves: CycloneDDS delivers an unregister notice
        time.sleep(0.1)
    finally:
        src.stop()
        lease.release()
    assert all(isinstance(e, NavIn) for e in events)
    n = events[0]
    assert isinstance(n, NavIn)
    assert n.nav.t_s == 2.0
    assert (n.north_m, n.east_m, n.nav.depth_m, n.nav.speed_mps) == (3.0, 4.0, 5.0, 1.5)
    assert n.nav.heading_rad == 0.0  # NED frames: the identity is north


# ------------------------------------------------------------------------------ sink
def test_sink_publishes_decision_setpoints_and_health() -> None:
    domain = DOMAIN + 2
    cfg = Ros2SinkConfig(kind="ros2", domain_id=domain, namespace="/t", diagnostics_period_s=0.05)
    geom = SonarGeometry.paper_9beam()
    av = Avoider(geom)
    level = np.random.default_rng(7).normal(60.0, 3.0, (geom.n_beams, geom.n_bins))
    d = av.step(Ping(0.0, level))
    names = tuple(d.collision_probability)
    sp = Setpoints(heading_rad=1.25, depth_m=4.0, speed_mps=1.5)
    ctx = LiveContext(geom, names, 1_800_000_000.0, "unit")
    out_ctl = LiveOutput(
        2.5, d, True, d.best_action, sp, dict(d.collision_probability), 3, LiveFlag.OK
    )
    odd = [  # what a sink must tolerate
        LiveOutput(0.2, None, True, "safe", sp, {"x": math.nan}, 0, LiveFlag.SONAR_LOST),
        LiveOutput(math.nan, None, False, "", None, {}, 0, LiveFlag.OK),
    ]
    sink = Ros2Sink(cfg)
    lease = DomainLease(domain, "127.0.0.1", "test reader")
    got: dict[str, list[Any]] = {}
    try:
        sink.open(ctx)
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        p = lease.participant
        kinds = {
            "/t/decision": msgs.AvoidanceDecision,
            "/t/in_control": msgs.Bool,
            "/t/setpoint/heading": msgs.Float64,
            "/t/setpoint/depth": msgs.Float64,
            "/t/setpoint/speed": msgs.Float64,
            "/diagnostics": msgs.DiagnosticArray,
        }
        readers = {
            t: DataReader(p, Topic(p, dds_topic_name(t), k), qos=reader_qos())
            for t, k in kinds.items()
        }

        def poll() -> None:
            for t, r in readers.items():
                got.setdefault(t, []).extend(s for s in r.take(10) if isinstance(s, kinds[t]))

        assert _wait(
            lambda: all(got.get(t) for t in kinds), lambda: (sink.publish(out_ctl), poll())
        )
        for o in odd:
            sink.publish(o)
    finally:
        sink.close()
        sink.close()
        lease.release()
    dec = got["/t/decision"][0]
    assert (dec.header.stamp.sec, dec.header.stamp.nanosec) == (1_800_000_002, 500_000_000)
    assert dec.header.frame_id == "base_link_frd"
    assert dec.action == d.best_action
    assert dec.best_action == d.best_action
    assert dec.takeover is True
    assert dec.health == 3
    assert tuple(dec.action_names) == names
    assert list(dec.collision_probability) == [d.collision_probability[n] for n in names]
    assert list(dec.expected_loss) == [d.expected_loss[n] for n in names]
    assert got["/t/in_control"][0].data is True
    assert got["/t/setpoint/heading"][0].data == 1.25
    assert got["/t/setpoint/depth"][0].data == 4.0
    assert got["/t/setpoint/speed"][0].data == 1.5
    status = got["/diagnostics"][0].status[0]
    assert status.level == 1  # health bits 0 and 1 set: PING_MALFORMED is not benign
    assert status.name == "fewbeam: unit"
    assert status.hardware_id == "fewbeam"
    values = {kv.key: kv.value for kv in status.values}
    assert values["PING_MALFORMED"] == "true"
    assert values["LEVELS_MISSING"] == "true"
    assert values["health_flags"] == "PING_MALFORMED|LEVELS_MISSING"
    assert values["in_control"] == "true"
    assert {f"risk.{n}" for n in names} <= set(values)


def test_sink_publish_before_open_says_so() -> None:
    sink = Ros2Sink(Ros2SinkConfig(kind="ros2", domain_id=DOMAIN))
    out = LiveOutput(0.0, None, False, "", None, {}, 0, LiveFlag.OK)
    with pytest.raises(RuntimeError, match="publish before open"):
        sink.publish(out)


# ------------------------------------------------------------------ the rclpy partner
FASTDDS_LOOPBACK_PROFILE = """<?xml version="1.0" encoding="UTF-8"?>
<profiles xmlns="http://www.eprosima.com">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>loopback_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="fewbeam_loopback" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>loopback_udp</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
</profiles>
"""


def _partner_python(custom_types: bool = False) -> Path:
    """The rclpy venv's interpreter, or skip with the reason ``make venv-ros`` left."""
    override = os.environ.get("FEWBEAM_ROS_PYTHON")
    if override:
        return Path(override)
    venv = REPO / ".venv-ros"
    py = venv / "bin" / "python"
    if not ((venv / ".fewbeam-ros-installed").is_file() and py.is_file()):
        failed = REPO / ".venv-ros.failed"
        pytest.skip(
            f"the rclpy partner venv could not be built: {failed.read_text().strip()}"
            if failed.is_file()
            else "no rclpy partner venv (.venv-ros): run `make venv-ros` (PyPI ros-rclpy 9.1.2)"
        )
    if custom_types and not (venv / ".fewbeam-ros-msgs-installed").is_file():
        failed = REPO / ".venv-ros-msgs.failed"
        pytest.skip(
            "marine_acoustic_msgs/fewbeam_msgs could not be built into .venv-ros: "
            + failed.read_text().strip()
            if failed.is_file()
            else "marine_acoustic_msgs/fewbeam_msgs are not built into .venv-ros: run "
            "`make venv-ros` (needs cmake and a C/C++ compiler)"
        )
    return py


def _partner_env(tmp_path: Path, domain: int) -> dict[str, str]:
    """The partner's environment: its domain, Fast DDS confined to 127.0.0.1."""
    profile = tmp_path / "fastdds_loopback.xml"
    profile.write_text(FASTDDS_LOOPBACK_PROFILE)
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("ROS_", "RMW_", "FASTDDS", "CYCLONE", "_ROS_WHEELS"))
    }
    return env | {
        "ROS_DOMAIN_ID": str(domain),
        "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
        "FASTDDS_DEFAULT_PROFILES_FILE": str(profile),
        "ROS_LOG_DIR": str(tmp_path / "roslog"),
        "HOME": str(tmp_path),
    }


def _start_partner(
    python: Path, args: dict[str, Any], env: dict[str, str]
) -> subprocess.Popen[str]:
    """The rclpy partner script in its own interpreter, its output captured as text."""
    return subprocess.Popen(
        [str(python), str(PARTNER), json.dumps(args)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_rclpy_partner_round_trip(tmp_path: Path) -> None:
    """A real ROS 2 node (rclpy + Fast DDS) sends odometry and receives set-points and health.

    Odometry from the partner → Ros2NavSource → the avoider's step (with a ping sent over
    DDS by a cyclonedds writer to Ros2SonarSource) → Ros2Sink → the partner, which decodes
    each message field by field. The set-point heading carries the partner's heading back,
    so the round trip is checked end to end.
    """
    python = _partner_python()
    domain = DOMAIN + 3
    env = _partner_env(tmp_path, domain)
    yaw_enu = math.radians(30.0)
    args = {
        "namespace": "/fbtest",
        "odom_topic": "/fbtest/odometry",
        "diagnostics_topic": "/diagnostics",
        "timeout_s": 20.0,
        "odometry": {
            "frame_id": "odom",
            "child_frame_id": "base_link",
            "position": [5.0, 7.0, -2.0],
            "orientation": [0.0, 0.0, math.sin(yaw_enu / 2), math.cos(yaw_enu / 2)],
            "linear": [1.25, 0.0, 0.0],
            "angular": [0.0, 0.0, 0.0],
        },
    }
    scfg = _sonar_cfg(domain, topic="/fbtest/sonar")
    geom = _geometry(scfg)
    ctx = LiveContext(geom, (), time.time(), "interop")
    events: list[Event] = []
    sonar = Ros2SonarSource(scfg, geom)
    nav = Ros2NavSource(Ros2NavConfig(driver="ros2", domain_id=domain, topic="/fbtest/odometry"))
    sink = Ros2Sink(
        Ros2SinkConfig(kind="ros2", domain_id=domain, namespace="/fbtest", diagnostics_period_s=0.1)
    )
    lease = DomainLease(domain, "127.0.0.1", "test ping writer")
    proc: subprocess.Popen[str] | None = None
    try:
        sonar.start(ctx, events.append)
        nav.start(ctx, events.append)
        sink.open(ctx)
        from cyclonedds.pub import DataWriter
        from cyclonedds.topic import Topic

        p = lease.participant
        w = DataWriter(p, Topic(p, "rt/fbtest/sonar", msgs.ProjectedSonarImage), qos=writer_qos())
        level = np.random.default_rng(5).normal(60.0, 3.0, (geom.n_beams, geom.n_bins))
        proc = _start_partner(python, args, env)
        av = Avoider(geom)
        deadline = time.monotonic() + 30.0
        k = 0
        while proc.poll() is None and time.monotonic() < deadline:
            stamp = ctx.unix_time(0.1 * k)
            w.write(_image(geom, level, np.arange(3), (int(stamp), int(stamp % 1 * 1e9))))
            k += 1
            time.sleep(0.05)
            pings = [e for e in events if isinstance(e, PingIn)]
            navs = [e for e in events if isinstance(e, NavIn)]
            if not (pings and navs):
                continue
            n = navs[-1].nav
            d = av.step(Ping(pings[-1].t_s, pings[-1].level_db), n)
            assert n.heading_rad is not None
            sp = Setpoints(heading_rad=n.heading_rad + 0.5, depth_m=3.0, speed_mps=1.0)
            sink.publish(
                LiveOutput(
                    pings[-1].t_s,
                    d,
                    True,
                    "port",
                    sp,
                    dict(d.collision_probability),
                    int(d.health.flags),
                    LiveFlag.OK,
                    ping=pings[-1],
                    nav=navs[-1],
                )
            )
        if proc.poll() is None:
            proc.kill()
        out, err = proc.communicate(timeout=10)
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
        sink.close()
        nav.stop()
        sonar.stop()
        lease.release()
    assert proc.returncode == 0, f"partner failed ({proc.returncode}):\n{out}\n{err[-3000:]}"
    report = json.loads(out.strip().splitlines()[-1])
    navs = [e for e in events if isinstance(e, NavIn)]
    assert navs, "no odometry from the partner arrived"
    n0 = navs[0]
    assert (n0.north_m, n0.east_m, n0.nav.depth_m) == (7.0, 5.0, 2.0)
    assert n0.nav.heading_rad == pytest.approx(math.radians(60.0))
    assert n0.nav.speed_mps == 1.25
    assert n0.source == "ros2 navigation /fbtest/odometry"
    got = report["received"]
    assert got["heading"] == pytest.approx(math.radians(60.0) + 0.5)
    assert (got["depth"], got["speed"], got["in_control"]) == (3.0, 1.0, True)
    diag = got["diagnostics"]["status"][0]
    assert diag["name"] == "fewbeam: interop"
    assert diag["hardware_id"] == "fewbeam"
    assert diag["values"]["action"] == "port"
    assert diag["values"]["in_control"] == "true"
    assert diag["level"] in (0, 1)
    graph = report["graph"]
    assert graph["/fbtest/decision"] == ["fewbeam_msgs/msg/AvoidanceDecision"]
    assert graph["/fbtest/sonar"] == ["marine_acoustic_msgs/msg/ProjectedSonarImage"]
    assert graph["/fbtest/setpoint/heading"] == ["std_msgs/msg/Float64"]
    assert graph["/diagnostics"] == ["diagnostic_msgs/msg/DiagnosticArray"]


def test_rclpy_partner_custom_types(tmp_path: Path) -> None:
    """The partner publishes ProjectedSonarImage and decodes our AvoidanceDecision.

    Needs marine_acoustic_msgs and fewbeam_msgs built into the partner's venv from
    fewbeam's .msg texts (``make venv-ros``). The partner's pings (sensor-data QoS, beams
    in a shuffled order) → Ros2SonarSource → the avoider → Ros2Sink → the partner, which
    decodes the decision field by field; it is compared with the one published.
    """
    python = _partner_python(custom_types=True)
    domain = DOMAIN + 4
    env = _partner_env(tmp_path, domain)
    scfg = _sonar_cfg(domain, topic="/fbcustom/sonar")
    geom = _geometry(scfg)
    level = np.random.default_rng(11).normal(62.0, 3.0, (geom.n_beams, geom.n_bins))
    perm = np.array([2, 0, 1])
    dirs = body_to_sonar(geom.beam_unit_vectors_body)[perm]
    args = {
        "namespace": "/fbcustom",
        "odom_topic": "/fbcustom/odometry",
        "diagnostics_topic": "/fbcustom/diagnostics",
        "timeout_s": 20.0,
        "odometry": {
            "frame_id": "map_ned",
            "child_frame_id": "base_link_frd",
            "position": [1.0, 2.0, 3.0],
            "orientation": [0.0, 0.0, 0.0, 1.0],
            "linear": [1.0, 0.0, 0.0],
            "angular": [0.0, 0.0, 0.0],
        },
        "image": {
            "topic": "/fbcustom/sonar",
            "dirs": dirs.tolist(),
            "ranges": [float(r) for r in geom.bin_centres_m],
            "dtype": 8,
            "data_hex": np.ascontiguousarray(level[perm].T.astype("<f4")).tobytes().hex(),
        },
    }
    ctx = LiveContext(geom, (), time.time(), "custom")
    events: list[Event] = []
    sonar = Ros2SonarSource(scfg, geom)
    nav = Ros2NavSource(Ros2NavConfig(driver="ros2", domain_id=domain, topic="/fbcustom/odometry"))
    sink = Ros2Sink(
        Ros2SinkConfig(
            kind="ros2",
            domain_id=domain,
            namespace="/fbcustom",
            diagnostics_topic="/fbcustom/diagnostics",
            diagnostics_period_s=0.1,
        )
    )
    published: dict[tuple[int, int], LiveOutput] = {}
    proc: subprocess.Popen[str] | None = None
    try:
        sonar.start(ctx, events.append)
        nav.start(ctx, events.append)
        sink.open(ctx)
        proc = _start_partner(python, args, env)
        av = Avoider(geom)
        deadline = time.monotonic() + 30.0
        used = 0
        while proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
            pings = [e for e in events if isinstance(e, PingIn)]
            navs = [e for e in events if isinstance(e, NavIn)]
            for ping in pings[used:]:
                used += 1
                d = av.step(Ping(ping.t_s, ping.level_db), navs[-1].nav if navs else None)
                out = LiveOutput(
                    ping.t_s,
                    d,
                    True,
                    d.best_action,
                    Setpoints(heading_rad=0.25, depth_m=3.0, speed_mps=1.0),
                    dict(d.collision_probability),
                    int(d.health.flags),
                    LiveFlag.OK,
                    ping=ping,
                )
                sink.publish(out)
                ns = round(ctx.unix_time(ping.t_s) * 1e9)
                published[divmod(ns, 1_000_000_000)] = out
        if proc.poll() is None:
            proc.kill()
        out_text, err = proc.communicate(timeout=10)
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
        sink.close()
        nav.stop()
        sonar.stop()
    assert proc.returncode == 0, f"partner failed ({proc.returncode}):\n{out_text}\n{err[-3000:]}"
    faults = [e for e in events if isinstance(e, InputFault)]
    assert not faults, faults[0].message
    pings = [e for e in events if isinstance(e, PingIn)]
    assert pings, "no ping from the partner arrived"
    np.testing.assert_array_equal(pings[0].level_db, level.astype(np.float32).astype(np.float64))
    dec = json.loads(out_text.strip().splitlines()[-1])["received"]["decision"]

    def off_ns(key: tuple[int, int]) -> float:
        return abs((key[0] - dec["stamp"][0]) * 1e9 + key[1] - dec["stamp"][1])

    key, sent = min(published.items(), key=lambda kv: off_ns(kv[0]))
    assert off_ns(key) < 1e3  # the ping's stamp, within float rounding of the run clock
    assert sent.decision is not None
    names = list(sent.decision.collision_probability)
    assert dec["frame_id"] == "base_link_frd"
    assert dec["action"] == sent.action
    assert dec["best_action"] == sent.decision.best_action
    assert dec["takeover"] is True
    assert dec["action_names"] == names
    assert dec["collision_probability"] == [sent.decision.collision_probability[n] for n in names]
    assert dec["expected_loss"] == [sent.decision.expected_loss[n] for n in names]
    assert dec["health"] == sent.health_flags
