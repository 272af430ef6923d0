"""``fewbeam bench``'s ROS 2 cases: ping in → decision out over loopback DDS.

:func:`bench_ros2_latency` wires the pieces by hand as the live loop wires them: a
cyclonedds writer (standing in for the sonar driver) publishes a ``ProjectedSonarImage``;
:class:`~fewbeam.live.ros2.Ros2SonarSource` turns it into a
:class:`~fewbeam.live.PingIn`; :meth:`fewbeam.Avoider.step` decides;
:class:`~fewbeam.live.ros2.Ros2Sink` publishes; a cyclonedds reader (standing in for the
helm) receives the ``AvoidanceDecision``. The latency is ping written → decision received
(``time.perf_counter``), with its three parts. :func:`bench_live_loop_latency` sends the
pings through :func:`fewbeam.live.run_live` instead. All in one process, on 127.0.0.1.
Importing this module needs the ``live`` extra (cyclonedds).
"""

from __future__ import annotations

import os
import queue
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from cyclonedds.core import Listener
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from fewbeam.avoider import Avoider, Decision
from fewbeam.bench._base import Progress, check
from fewbeam.io import body_to_sonar
from fewbeam.live import (
    Event,
    LiveConfig,
    LiveContext,
    LiveFlag,
    LiveOutput,
    LiveSummary,
    PingIn,
    Ros2SinkConfig,
    Ros2SonarConfig,
    live_config_from_dict,
    run_live,
)
from fewbeam.live import ros2 as msgs
from fewbeam.live.ros2 import (
    DomainLease,
    Ros2Sink,
    Ros2SonarSource,
    dds_topic_name,
    reader_qos,
    writer_qos,
)
from fewbeam.sonar import Ping, SonarGeometry

__all__ = ["bench_live_loop_latency", "bench_ros2_latency"]

_TIMEOUT_S = 2.0

#: A sonar image for a ping time (Unix s), levels drawn from the case's generator.
Images = Callable[[float], msgs.ProjectedSonarImage]


def _ms(samples_s: list[float]) -> dict[str, float]:
    a = np.asarray(samples_s, dtype=np.float64) * 1e3
    return {
        "p50": float(np.percentile(a, 50)),
        "p99": float(np.percentile(a, 99)),
        "max": float(a.max()),
    }


# ------------------------------------------------------------------ shared DDS pieces
def _sonar_images(geom: SonarGeometry, seed: int) -> Images:
    """Sonar images of the prototype's beams with N(60, 3) dB levels (a fresh generator)."""
    rng = np.random.default_rng(seed)
    dirs = [msgs.Vector3(*map(float, d)) for d in body_to_sonar(geom.beam_unit_vectors_body)]
    ranges = [float(r) for r in geom.bin_centres_m]

    def image(t: float) -> msgs.ProjectedSonarImage:
        level = rng.normal(60.0, 3.0, (geom.n_beams, geom.n_bins)).astype("<f4")
        sec, frac = divmod(t, 1.0)
        return msgs.ProjectedSonarImage(
            msgs.Header(msgs.Time(int(sec), int(frac * 1e9)), "sonar"),
            msgs.PingInfo(),
            dirs,
            ranges,
            msgs.SonarImageData(False, 8, geom.n_beams, level.T.tobytes()),  # type: ignore[arg-type]
        )

    return image


def _sonar_writer(participant: Any, ros_topic: str) -> Any:
    """A writer of sonar images on ``ros_topic``, standing in for the sonar driver."""
    topic = Topic(participant, dds_topic_name(ros_topic), msgs.ProjectedSonarImage)
    return DataWriter(participant, topic, qos=writer_qos())


def _decision_reader(participant: Any, ros_topic: str, on_data: Callable[[Any], None]) -> Any:
    """A reader of decisions on ``ros_topic`` calling ``on_data(reader)``, the helm's stand-in.

    Keep the reader referenced: cyclonedds deletes it with its Python object.
    """
    listener = Listener(on_data_available=on_data)  # type: ignore[no-untyped-call]
    topic = Topic(participant, dds_topic_name(ros_topic), msgs.AvoidanceDecision)
    return DataReader(participant, topic, qos=reader_qos(), listener=listener)


# ------------------------------------------------------------------- wired by hand
def bench_ros2_latency(
    n_pings: int, progress: Progress | None = None, *, seed: int = 0
) -> dict[str, Any]:
    """Ping written → decision received over loopback ROS 2 (cyclonedds), in ms.

    Parameters
    ----------
    n_pings
        Pings timed (after the discovery and a short warm-up).
    progress
        Called with a line before the run.
    seed
        Seed of the ping levels' generator.

    Returns
    -------
    dict
        ``latency_ms`` (p50/p99/max), its parts ``ping_in_ms`` (writer → PingIn),
        ``step_ms`` (the avoider) and ``decision_out_ms`` (publish → received),
        ``ping_interval_ms``, ``margin`` (interval ÷ p99 latency), ``n_pings``.

    Raises
    ------
    BenchmarkCheckError
        A ping or decision did not arrive, or a decision received differs from the one
        published.
    """
    if progress:
        progress(f"ROS 2 latency over loopback ({n_pings} pings)")
    geom = SonarGeometry.paper_9beam()
    domain = 200 + os.getpid() % 30
    scfg, kcfg = _hand_wired_configs(f"/fewbeam_bench_{os.getpid()}", domain)
    ctx = LiveContext(geom, (), time.time(), "bench")
    pings: queue.Queue[tuple[Event, float]] = queue.Queue()
    decisions: queue.Queue[tuple[Any, float]] = queue.Queue()
    source = Ros2SonarSource(scfg, geom)
    sink = Ros2Sink(kcfg)
    lease = DomainLease(domain, "127.0.0.1", "bench")
    lock = threading.Lock()
    alive: list[Any] = []

    def on_decision(reader: Any) -> None:
        with lock:
            for s in reader.take(16):
                if isinstance(s, msgs.AvoidanceDecision):
                    decisions.put((s, time.perf_counter()))

    try:
        source.start(ctx, lambda e: pings.put((e, time.perf_counter())))
        sink.open(ctx)
        p = lease.participant
        assert p is not None
        writer = _sonar_writer(p, scfg.topic)
        alive.append(_decision_reader(p, sink.topic("decision"), on_decision))
        images = _sonar_images(geom, seed)

        def image(k: int) -> msgs.ProjectedSonarImage:
            return images(ctx.unix_time(k * geom.ping_interval_s))

        # Discovery: resend until a ping gets through.
        deadline = time.monotonic() + 10.0
        while pings.empty() and time.monotonic() < deadline:
            writer.write(image(0))
            time.sleep(0.02)
        check(not pings.empty(), "no ping reached Ros2SonarSource over loopback in 10 s")
        times = _time_hand_wired(n_pings, writer, image, Avoider(geom), sink, pings, decisions)
    finally:
        alive.clear()
        sink.close()
        source.stop()
        lease.release()
    return _hand_wired_summary(times, geom.ping_interval_s * 1e3, n_pings)


def _hand_wired_configs(ns: str, domain: int) -> tuple[Ros2SonarConfig, Ros2SinkConfig]:
    """The sonar source's and the sink's settings: namespace ``ns`` on DDS ``domain``."""
    beam = {"name": "B", "azimuth_width_deg": 10.0, "elevation_width_deg": 10.0}
    scfg = Ros2SonarConfig.model_validate(
        {"driver": "ros2", "topic": f"{ns}/sonar", "domain_id": domain, "beams": [beam]}
    )
    return scfg, Ros2SinkConfig(kind="ros2", namespace=ns, domain_id=domain)


def _time_hand_wired(
    n_pings: int,
    writer: Any,
    image: Callable[[int], msgs.ProjectedSonarImage],
    av: Avoider,
    sink: Ros2Sink,
    pings: queue.Queue[tuple[Event, float]],
    decisions: queue.Queue[tuple[Any, float]],
) -> dict[str, list[float]]:
    """Ping by ping, after 20 warm-up pings: written → PingIn → decided → received (s)."""
    times: dict[str, list[float]] = {"latency": [], "in": [], "step": [], "out": []}
    k0 = 1
    warm = 20
    discovered = False
    for k in range(k0, k0 + warm + n_pings):
        while not pings.empty():
            pings.get_nowait()
        while not decisions.empty():
            decisions.get_nowait()
        msg = image(k)
        t0 = time.perf_counter()
        writer.write(msg)
        ev, t1 = pings.get(timeout=_TIMEOUT_S)
        check(isinstance(ev, PingIn), f"ping {k} was rejected: {ev}")
        assert isinstance(ev, PingIn)
        d = av.step(Ping(ev.t_s, ev.level_db))
        t2 = time.perf_counter()
        sink.publish(_live_output(ev, d))
        try:
            got, t3 = decisions.get(timeout=_TIMEOUT_S if discovered else 10.0)
        except queue.Empty:
            check(False, f"decision {k} did not arrive within {_TIMEOUT_S} s")
            raise
        discovered = True
        check(
            got.action == d.action and got.health == int(d.health.flags),
            f"decision {k} received differs from the one published",
        )
        if k - k0 >= warm:
            times["latency"].append(t3 - t0)
            times["in"].append(t1 - t0)
            times["step"].append(t2 - t1)
            times["out"].append(t3 - t2)
    return times


def _live_output(ev: PingIn, d: Decision) -> LiveOutput:
    """The loop's output for a decision on a ping, as ``fewbeam live`` hands it to a sink."""
    return LiveOutput(
        ev.t_s,
        d,
        d.takeover,
        d.action,
        None,
        dict(d.collision_probability),
        int(d.health.flags),
        LiveFlag.OK,
        ping=ev,
    )


def _hand_wired_summary(
    times: dict[str, list[float]], interval_ms: float, n_pings: int
) -> dict[str, Any]:
    latency = _ms(times["latency"])
    return {
        "latency_ms": latency,
        "ping_in_ms": _ms(times["in"]),
        "step_ms": _ms(times["step"]),
        "decision_out_ms": _ms(times["out"]),
        "ping_interval_ms": interval_ms,
        "margin": interval_ms / latency["p99"],
        "n_pings": n_pings,
    }


# ------------------------------------------------------------- through the live loop
def bench_live_loop_latency(
    n_pings: int,
    progress: Progress | None = None,
    *,
    seed: int = 0,
    interval_s: float = 0.05,
) -> dict[str, Any]:
    """Ping written → decision received through ``fewbeam live``'s own loop, in ms.

    As :func:`bench_ros2_latency`, but the ping goes through the whole live path:
    :func:`fewbeam.live.run_live` on a configuration with a ``ros2`` sonar and a ``ros2``
    sink (its queue, the avoider, the helm's set-points, the run log on its thread), in a
    thread of this process; pings are written every ``interval_s`` (the configuration's
    ping interval), so the figure includes what a real ping stream meets.

    Returns
    -------
    dict
        ``latency_ms`` (p50/p99/max), ``ping_interval_ms``, ``margin``, ``n_pings``,
        ``late`` (decisions the loop itself flagged late).

    Raises
    ------
    BenchmarkCheckError
        No ping got through, or decisions went missing.
    """
    if progress:
        progress(f"fewbeam live loop latency over loopback ROS 2 ({n_pings} pings)")
    domain = 170 + os.getpid() % 30
    ns = f"/fewbeam_loop_{os.getpid()}"
    geom = SonarGeometry.paper_9beam()
    cfg = _live_loop_config(geom, ns, domain, interval_s)
    with tempfile.TemporaryDirectory(prefix="fewbeam-bench-") as tmp:
        loop = _LoopThread(cfg, Path(tmp))
        lease = DomainLease(domain, "127.0.0.1", "bench-loop")
        alive: list[Any] = []
        stamped = _StampedDecisions()
        try:
            loop.thread.start()
            check(
                loop.ready.wait(60.0) and not loop.errors,
                f"the live loop did not start: {loop.errors}",
            )
            p = lease.participant
            assert p is not None
            writer = _sonar_writer(p, f"{ns}/sonar")
            alive.append(_decision_reader(p, f"{ns}/decision", stamped.on_data))
            stamped.drive(writer, _sonar_images(geom, seed), n_pings, interval_s)
            lat, lost = stamped.latencies()
            check(len(lat) > 0, "no decision came back through the live loop")
            check(
                lost <= max(1, n_pings // 100), f"{lost} of {n_pings} decisions did not come back"
            )
        finally:
            loop.stop.set()
            loop.thread.join(timeout=30.0)
            alive.clear()
            lease.release()
    latency = _ms(lat)
    interval_ms = interval_s * 1e3
    return {
        "latency_ms": latency,
        "ping_interval_ms": interval_ms,
        "margin": interval_ms / latency["p99"],
        "n_pings": n_pings,
        "lost": lost,
        "late": loop.summaries[0].n_late if loop.summaries else None,
    }


def _live_loop_config(geom: SonarGeometry, ns: str, domain: int, interval_s: float) -> LiveConfig:
    """A live configuration: ``geom``'s beams on a ``ros2`` sonar, a ``ros2`` sink, no event log."""
    beams = [
        {
            "name": b.name,
            "azimuth_deg": float(np.degrees(b.azimuth_rad)),
            "elevation_deg": float(np.degrees(b.elevation_rad)),
            "azimuth_width_deg": float(np.degrees(b.azimuth_width_rad)),
            "elevation_width_deg": float(np.degrees(b.elevation_width_rad)),
            "fans": list(b.fans),
        }
        for b in geom.beams
    ]
    return live_config_from_dict(
        {
            "live": {"name": "bench", "ping_interval_s": interval_s, "event_log": None},
            "sonar": {"driver": "ros2", "topic": f"{ns}/sonar", "domain_id": domain,
                      "n_bins": geom.n_bins, "max_range_m": geom.max_range_m, "beams": beams},
            "sinks": [{"kind": "ros2", "namespace": ns, "domain_id": domain}],
        },
        "bench",
    )  # fmt: skip


class _LoopThread:
    """:func:`fewbeam.live.run_live` on ``cfg`` in a daemon thread until ``stop`` is set.

    ``ready`` is set when the loop is ready (or failed: its exception is in ``errors``);
    its summary is in ``summaries`` once it returned.
    """

    def __init__(self, cfg: LiveConfig, run_dir: Path) -> None:
        self.cfg = cfg
        self.run_dir = run_dir
        self.ready = threading.Event()
        self.stop = threading.Event()
        self.summaries: list[LiveSummary] = []
        self.errors: list[BaseException] = []
        self.thread = threading.Thread(target=self._run, name="fewbeam-bench-live", daemon=True)

    def _run(self) -> None:
        try:
            self.summaries.append(
                run_live(self.cfg, run_dir=self.run_dir, stop=self.stop, source_name="bench",
                         on_ready=lambda _ctx: self.ready.set())
            )  # fmt: skip
        except BaseException as exc:  # reported by the bench
            self.errors.append(exc)
            self.ready.set()


class _StampedDecisions:
    """Pings written with a stamp to the millisecond, decisions matched to them by stamp."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.sent: dict[int, float] = {}
        self.received: dict[int, float] = {}
        self.answered = threading.Event()

    def on_data(self, reader: Any) -> None:
        """The reader's listener: each new decision's latency, by its ping's stamp."""
        now = time.perf_counter()
        with self.lock:
            for s in reader.take(16):
                if isinstance(s, msgs.AvoidanceDecision):
                    self.answered.set()
                    stamp = s.header.stamp
                    k = round((float(stamp.sec) + 1e-9 * float(stamp.nanosec)) * 1e3)
                    if k in self.sent and k not in self.received:
                        self.received[k] = now - self.sent[k]

    def ping(self, writer: Any, images: Images, timed: bool) -> None:
        """Write a ping stamped now (to the ms, the decision's key); time it if ``timed``."""
        t = round(time.time(), 3)
        msg = images(t)
        with self.lock:
            if timed:
                self.sent[round(t * 1e3)] = time.perf_counter()
        writer.write(msg)

    def drive(self, writer: Any, images: Images, n_pings: int, interval_s: float) -> None:
        """Untimed pings until a decision comes back and 20 more, then ``n_pings`` timed
        ones every ``interval_s``; wait (bounded) for their decisions."""
        deadline = time.monotonic() + 15.0
        while not self.answered.is_set() and time.monotonic() < deadline:
            self.ping(writer, images, False)
            time.sleep(interval_s)
        check(self.answered.is_set(), "no decision came back through the live loop in 15 s")
        for _ in range(20):
            self.ping(writer, images, False)
            time.sleep(interval_s)
        next_t = time.perf_counter()
        for _ in range(n_pings):
            next_t += interval_s
            self.ping(writer, images, True)
            time.sleep(max(0.0, next_t - time.perf_counter()))
        deadline = time.monotonic() + _TIMEOUT_S
        while time.monotonic() < deadline:
            with self.lock:
                if len(self.received) == len(self.sent):
                    break
            time.sleep(0.01)

    def latencies(self) -> tuple[list[float], int]:
        """The latencies received (s) and how many timed pings got no decision."""
        with self.lock:
            return list(self.received.values()), len(self.sent) - len(self.received)
