"""ROS 2 bags: round trips, foreign readers, layouts, foreign and damaged bags."""

from __future__ import annotations

import dataclasses
import math
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from io_fixtures import make_log
from io_helpers import NAV_ATTITUDE, NAV_EXACT, assert_avoidance_equal, assert_same_array

from fewbeam import SonarGeometry
from fewbeam.errors import FileFormatError
from fewbeam.io import (
    BagReadError,
    RunLog,
    body_to_sonar,
    export_bag,
    import_bag,
    sonar_to_body,
)
from fewbeam.io._rosmsgs import DECISION_TYPE, IMAGE_TYPE, typestore

pytestmark = pytest.mark.tools

STORAGES = ["sqlite3", "mcap"]


def _check_round_trip(log: RunLog, back: RunLog) -> None:
    assert back.geometry == log.geometry
    assert_same_array(back.ping_time_s, log.ping_time_s)
    for name in NAV_EXACT:
        if name == "altitude_m":  # nav_msgs/Odometry has no altitude
            assert np.isnan(back.navigation.altitude_m).all()
            continue
        assert_same_array(back.navigation.column(name), log.navigation.column(name))
    for name in NAV_ATTITUDE:  # through a quaternion: rounding only
        np.testing.assert_allclose(
            back.navigation.column(name), log.navigation.column(name), rtol=0, atol=1e-12
        )
    assert_avoidance_equal(back, log)
    assert back.environment == log.environment
    assert back.provenance == log.provenance
    assert back.truth is None  # truth is not exported


@pytest.mark.parametrize("storage", STORAGES)
def test_round_trip_level_db(tmp_path: Path, storage: str) -> None:
    log = make_log()
    bag = export_bag(log, tmp_path / "bag", storage)  # type: ignore[arg-type]
    back = import_bag(bag)
    assert back.counts is None
    assert_same_array(back.level_db, log.level_db)  # float32-representable values: exact
    _check_round_trip(log, back)


@pytest.mark.parametrize("storage", STORAGES)
def test_round_trip_counts(tmp_path: Path, storage: str) -> None:
    log = make_log(counts=True)
    back = import_bag(export_bag(log, tmp_path / "bag", storage))  # type: ignore[arg-type]
    assert back.level_db is None
    assert back.counts is not None
    assert log.counts is not None
    assert_same_array(back.counts.counts, log.counts.counts)
    assert back.counts.tvg_spreading_db == log.counts.tvg_spreading_db
    _check_round_trip(log, back)


def test_level_db_not_float32_is_rounded(tmp_path: Path) -> None:
    log = make_log()
    assert log.level_db is not None
    odd = dataclasses.replace(log, level_db=log.level_db + 1e-9)
    back = import_bag(export_bag(odd, tmp_path / "bag"))
    assert back.level_db is not None
    expected = (log.level_db + 1e-9).astype(np.float32).astype(np.float64)
    assert_same_array(back.level_db, expected)


@pytest.mark.parametrize("storage", STORAGES)
def test_rosbags_anyreader_reads_every_message(tmp_path: Path, storage: str) -> None:
    from rosbags.highlevel import AnyReader

    log = make_log()
    bag = export_bag(log, tmp_path / "bag", storage)  # type: ignore[arg-type]
    counts: dict[str, int] = {}
    with AnyReader([bag]) as reader:  # no default typestore: definitions come from the bag
        for conn, ns, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == ns
            if conn.msgtype == IMAGE_TYPE:
                assert msg.image.beam_count == 9
                assert len(msg.image.data) == 9 * 219 * 4
    assert counts == {
        "/fewbeam/sonar/image": 20,
        "/fewbeam/nav/odom": log.navigation.n_nav,
        "/fewbeam/avoidance/decision": 20,
    }


def test_mcap_reader_decodes_every_message(tmp_path: Path) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    log = make_log()
    assert log.avoidance is not None
    bag = export_bag(log, tmp_path / "bag", "mcap")
    decisions = []
    n = 0
    with open(bag / "bag.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, _channel, _message, decoded in reader.iter_decoded_messages():
            n += 1
            if schema is not None and schema.name == DECISION_TYPE:
                decisions.append(decoded)
    assert n == 20 + log.navigation.n_nav + 20
    assert [d.action for d in decisions] == list(log.avoidance.action)
    assert [d.takeover for d in decisions] == log.avoidance.takeover.tolist()
    assert (
        list(decisions[3].collision_probability) == log.avoidance.collision_probability[3].tolist()
    )
    assert decisions[0].action_names == list(log.avoidance.action_names)


def test_image_is_range_major_in_sonar_frame(tmp_path: Path) -> None:
    from rosbags.highlevel import AnyReader

    log = make_log()
    assert log.level_db is not None
    bag = export_bag(log, tmp_path / "bag")
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.msgtype == IMAGE_TYPE]
        conn, _, raw = next(iter(reader.messages(connections=conns)))
        msg = reader.deserialize(raw, conn.msgtype)
    data = np.frombuffer(bytes(msg.image.data), dtype="<f4")
    bin_, beam = 17, 4
    assert data[bin_ * 9 + beam] == np.float32(log.level_db[0, beam, bin_])
    d = msg.beam_directions
    # beam 2 is the centre: straight ahead is +Z; H+2 (row 4) is to starboard: +Y
    assert (d[2].x, d[2].y, d[2].z) == (0.0, 0.0, 1.0)
    assert d[4].y > 0
    assert d[4].x == 0.0
    # V+2 (row 8) points up: +X
    assert d[8].x > 0
    np.testing.assert_allclose(msg.ranges, log.geometry.bin_centres_m.astype(np.float32))


def test_frame_mapping_is_a_rotation() -> None:
    m = body_to_sonar(np.eye(3))
    assert np.linalg.det(m) == pytest.approx(1.0)
    np.testing.assert_array_equal(sonar_to_body(body_to_sonar(np.eye(3))), np.eye(3))


# ----------------------------------------------------------------------- foreign bags
def _write_foreign(
    path: Path,
    layout: str,
    *,
    storage: str = "sqlite3",
    topics: tuple[str, ...] = ("/sonar/ping",),
    rng_seed: int = 3,
    beam_order: list[int] | None = None,
) -> tuple[np.ndarray, SonarGeometry]:
    """A bag as another tool would write it: our geometry, other topics, chosen layout."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = typestore()
    T = store.types
    g = SonarGeometry.horizontal_fan(5) if beam_order is None else SonarGeometry.paper_9beam()
    order = list(range(g.n_beams)) if beam_order is None else beam_order
    rng = np.random.default_rng(rng_seed)
    levels = (rng.integers(0, 800, (6, g.n_beams, g.n_bins)) / 8.0).astype(np.float32)
    dirs = body_to_sonar(g.beam_unit_vectors_body)[order]
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=8, storage_plugin=plugin) as w:
        conns = [w.add_connection(t, IMAGE_TYPE, typestore=store) for t in topics]
        odom = w.add_connection("/vehicle/odometry", "nav_msgs/msg/Odometry", typestore=store)
        for i in range(6):
            ns = 1_700_000_000_000_000_000 + i * 100_000_000
            stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
            header = T["std_msgs/msg/Header"](stamp=stamp, frame_id="sonar")
            frame = levels[i][order]  # (n_beams, n_bins) in bag beam order
            arr = frame if layout == "beam-major" else frame.T
            img = T[IMAGE_TYPE](
                header=header,
                ping_info=T["marine_acoustic_msgs/msg/PingInfo"](
                    frequency=900e3,
                    sound_speed=1480.0,
                    tx_beamwidths=np.array([], dtype=np.float32),
                    rx_beamwidths=np.array([], dtype=np.float32),
                ),
                beam_directions=[
                    T["geometry_msgs/msg/Vector3"](x=float(v[0]), y=float(v[1]), z=float(v[2]))
                    for v in dirs
                ],
                ranges=g.bin_centres_m.astype(np.float32),
                image=T["marine_acoustic_msgs/msg/SonarImageData"](
                    is_bigendian=False,
                    dtype=8,
                    beam_count=g.n_beams,
                    data=np.frombuffer(np.ascontiguousarray(arr, "<f4").tobytes(), np.uint8),
                ),
            )
            for c in conns:
                w.write(c, ns, store.serialize_cdr(img, IMAGE_TYPE))
            # REP 103 odometry: ENU world, FLU body, heading 30 deg east of north
            yaw_enu = math.radians(60.0)
            odo = T["nav_msgs/msg/Odometry"](
                header=T["std_msgs/msg/Header"](stamp=stamp, frame_id="odom"),
                child_frame_id="base_link",
                pose=T["geometry_msgs/msg/PoseWithCovariance"](
                    pose=T["geometry_msgs/msg/Pose"](
                        position=T["geometry_msgs/msg/Point"](x=2.0 * i, y=1.0, z=-5.0),
                        orientation=T["geometry_msgs/msg/Quaternion"](
                            x=0.0, y=0.0, z=math.sin(yaw_enu / 2), w=math.cos(yaw_enu / 2)
                        ),
                    ),
                    covariance=np.zeros(36),
                ),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](
                        linear=T["geometry_msgs/msg/Vector3"](x=1.5, y=0.2, z=0.0),
                        angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.1),
                    ),
                    covariance=np.zeros(36),
                ),
            )
            w.write(odom, ns + 1, store.serialize_cdr(odo, "nav_msgs/msg/Odometry"))
    return levels.astype(np.float64), g


@pytest.mark.parametrize("layout", ["range-major", "beam-major"])
def test_both_layouts_import(tmp_path: Path, layout: str) -> None:
    levels, _g = _write_foreign(tmp_path / "bag", layout)
    log = import_bag(tmp_path / "bag", layout=layout)  # type: ignore[arg-type]
    assert_same_array(log.level_db, levels)
    other = "beam-major" if layout == "range-major" else "range-major"
    wrong = import_bag(tmp_path / "bag", layout=other)  # type: ignore[arg-type]
    assert not np.array_equal(wrong.level_db, levels)


def test_foreign_bag_imports(tmp_path: Path) -> None:
    levels, g = _write_foreign(tmp_path / "bag", "beam-major", storage="mcap")
    log = import_bag(tmp_path / "bag", layout="beam-major")
    assert log.avoidance is None
    assert log.truth is None
    # geometry built from directions: a horizontal fan with the centre beam named C
    assert log.geometry.beam_names == ("H-2", "H-1", "C", "H+1", "H+2")
    np.testing.assert_allclose(
        log.geometry.beam_unit_vectors_body, g.beam_unit_vectors_body, atol=1e-7
    )
    assert log.geometry.n_bins == 219
    assert log.geometry.max_range_m == pytest.approx(50.0, rel=1e-6)
    assert any("built from the bag's beam directions" in n for n in log.provenance.notes)
    assert log.provenance.created_utc.startswith("2023-11-14T22:13:20")
    assert log.environment is not None
    assert log.environment.frequency_hz == 900e3
    assert_same_array(log.level_db, levels)
    nav = log.navigation
    # ENU (x east, y north, z up) -> NED
    np.testing.assert_array_equal(nav.north_m, np.ones(6))
    np.testing.assert_array_equal(nav.east_m, 2.0 * np.arange(6))
    np.testing.assert_array_equal(nav.depth_m, np.full(6, 5.0))
    np.testing.assert_allclose(nav.heading_rad, math.radians(30.0), atol=1e-12)
    np.testing.assert_array_equal(nav.sway_mps, np.full(6, -0.2))  # FLU left -> FRD right
    np.testing.assert_array_equal(nav.yaw_rate_rps, np.full(6, -0.1))  # CCW -> to port
    np.testing.assert_allclose(log.ping_time_s - log.ping_time_s[0], np.arange(6) / 10, atol=3e-7)
    rel = import_bag(tmp_path / "bag", layout="beam-major", time_offset_ns="first")
    assert_same_array(rel.ping_time_s, np.arange(6) / 10)  # exact relative to the first stamp
    assert_same_array(rel.navigation.t_s, np.arange(6) / 10)  # header stamps, not record times


def test_geometry_given_reorders_beams(tmp_path: Path) -> None:
    order = [8, 0, 3, 1, 2, 4, 5, 7, 6]
    levels, g = _write_foreign(tmp_path / "bag", "range-major", beam_order=order)
    log = import_bag(tmp_path / "bag", geometry=g)
    assert log.geometry is g
    assert_same_array(log.level_db, levels)


def test_geometry_mismatch(tmp_path: Path) -> None:
    _write_foreign(tmp_path / "bag", "range-major")
    with pytest.raises(FileFormatError, match="the bag has 5 beams, the geometry 9"):
        import_bag(tmp_path / "bag", geometry=SonarGeometry.paper_9beam())


def test_ambiguous_topics_listed(tmp_path: Path) -> None:
    _write_foreign(tmp_path / "bag", "range-major", topics=("/sonar/a", "/sonar/b"))
    with pytest.raises(
        FileFormatError,
        match=r"several .*ProjectedSonarImage topics .*"
        r"\(/sonar/a, /sonar/b\).*topics: ",
    ):
        import_bag(tmp_path / "bag")
    assert import_bag(tmp_path / "bag", image_topic="/sonar/b").n_pings == 6


def test_missing_topic_listed(tmp_path: Path) -> None:
    _write_foreign(tmp_path / "bag", "range-major")
    with pytest.raises(FileFormatError, match=r"no topic '/nope' for image; topics: /sonar/ping"):
        import_bag(tmp_path / "bag", image_topic="/nope")


# ------------------------------------------------------------------------ damaged bags
def _first_pings_equal(part: RunLog, full: RunLog) -> None:
    n = part.n_pings
    assert 0 < n < full.n_pings
    assert part.level_db is not None
    assert full.level_db is not None
    assert_same_array(part.level_db, full.level_db[:n])
    assert_same_array(part.ping_time_s, full.ping_time_s[:n])


def test_truncated_mcap_keeps_messages_and_raises(tmp_path: Path) -> None:
    log = make_log()
    bag = export_bag(log, tmp_path / "bag", "mcap")
    f = bag / "bag.mcap"
    f.write_bytes(f.read_bytes()[: int(f.stat().st_size * 0.3)])
    with pytest.raises(
        BagReadError,
        match=r"bag at message \d+ \(after stamp \d+ ns\): file cut "
        r"short .* at byte \d+",
    ) as info:
        import_bag(bag)
    assert isinstance(info.value, FileFormatError)
    assert info.value.partial is not None
    _first_pings_equal(info.value.partial, log)
    kept = import_bag(bag, on_error="keep")
    _first_pings_equal(kept, log)
    assert kept.n_pings == info.value.partial.n_pings
    assert "stopped at message" in kept.provenance.notes[-1]


def _corrupt_blob(bag: Path, message_id: int) -> None:
    with sqlite3.connect(bag / "bag.db3") as db:
        db.execute("UPDATE messages SET data = substr(data, 1, 40) WHERE id = ?", (message_id,))


def test_corrupt_sqlite_message_keeps_messages_and_raises(tmp_path: Path) -> None:
    log = make_log()
    bag = export_bag(log, tmp_path / "bag", "sqlite3")
    with sqlite3.connect(bag / "bag.db3") as db:
        ((victim,),) = db.execute(
            "SELECT messages.id FROM messages JOIN topics ON topic_id = topics.id "
            "WHERE topics.name = '/fewbeam/sonar/image' ORDER BY timestamp LIMIT 1 OFFSET 8"
        )
    _corrupt_blob(bag, victim)
    with pytest.raises(BagReadError, match=r"bag at message \d+ .*cannot be decoded") as info:
        import_bag(bag)
    part = info.value.partial
    assert part is not None
    assert part.n_pings == 8
    _first_pings_equal(part, log)
    kept = import_bag(bag, on_error="keep")
    assert kept.n_pings == 8


def test_corrupt_sqlite_pages_raise_with_position(tmp_path: Path) -> None:
    bag = export_bag(make_log(), tmp_path / "bag", "sqlite3")
    db = bag / "bag.db3"
    data = bytearray(db.read_bytes())
    page = 4096
    for k in range(page * 3, len(data) - page, page * 5):
        data[k : k + 64] = b"\xff" * 64
    db.write_bytes(bytes(data))
    with pytest.raises(FileFormatError, match=r"bag( at (open|message \d+))?"):
        import_bag(bag)


def test_not_a_bag(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match="no such bag"):
        import_bag(tmp_path / "nothing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileFormatError, match=r"empty at open: cannot open the bag"):
        import_bag(tmp_path / "empty")


def test_export_refuses_existing(tmp_path: Path) -> None:
    (tmp_path / "bag").mkdir()
    with pytest.raises(FileFormatError, match="exists already"):
        export_bag(make_log(), tmp_path / "bag")


def test_export_negative_time_needs_offset(tmp_path: Path) -> None:
    log = make_log()
    early = dataclasses.replace(log, ping_time_s=log.ping_time_s - 1.0)
    with pytest.raises(ValueError, match="must not be negative"):
        export_bag(early, tmp_path / "bag")
    bag = export_bag(early, tmp_path / "bag", time_offset_ns=10**9)
    back = import_bag(bag, time_offset_ns=10**9)
    np.testing.assert_allclose(back.ping_time_s, early.ping_time_s, atol=1e-9)


def test_fan_widths_from_unequal_centres() -> None:
    from fewbeam.io._geometry_from_bag import fan_widths_from_centres

    w = np.degrees(fan_widths_from_centres(np.radians([-35.0, -15.0, 0.0, 15.0, 35.0])))
    np.testing.assert_allclose(w, [22.0, 18.0, 12.0, 18.0, 22.0], atol=1e-9)
    c = np.radians([-35.0, -15.0, 0.0, 15.0, 35.0])
    wr = np.radians(w)
    np.testing.assert_allclose(c[:-1] + wr[:-1] / 2, c[1:] - wr[1:] / 2, atol=1e-12)  # tiles


def test_built_cross_geometry(tmp_path: Path) -> None:
    order = list(range(9))
    _write_foreign(tmp_path / "bag", "range-major", beam_order=order)
    log = import_bag(tmp_path / "bag")
    g = log.geometry
    assert g.beam_names == ("H-2", "H-1", "C", "H+1", "H+2", "V-2", "V-1", "V+1", "V+2")
    assert g.beams[2].fans == ("H", "V")
    assert g.horizontal_fan_indices == (0, 1, 2, 3, 4)
