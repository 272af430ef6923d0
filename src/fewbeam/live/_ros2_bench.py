"""``fewbeam bench``'s ROS 2 case: ping in → decision out over loopback DDS.

Wired by hand as the live loop wires it: a cyclonedds writer (standing in for the sonar
driver) publishes a ``ProjectedSonarImage``; :class:`~fewbeam.live._ros2.Ros2SonarSource`
turns it into a :class:`~fewbeam.live._types.PingIn`; :meth:`fewbeam.Avoider.step` decides;
:class:`~fewbeam.live._ros2.Ros2Sink` publishes; a cyclonedds reader (standing in for the
helm) receives the ``AvoidanceDecision``. The latency is ping written → decision received
(``time.perf_counter``), with its three parts. All in one process, on 127.0.0.1.
"""

from __future__ import annotations

import os
import queue
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from fewbeam.avoider import Avoider
from fewbeam.io import body_to_sonar
from fewbeam.live import _ros2_types as msgs
from fewbeam.live._config import Ros2SinkConfig, Ros2SonarConfig
from fewbeam.live._ros2 import Ros2Sink, Ros2SonarSource
from fewbeam.live._ros2_dds import DomainLease, dds_topic_name, reader_qos, writer_qos
from fewbeam.live._types import Event, LiveContext, LiveFlag, LiveOutput, PingIn
from fewbeam.sonar import Ping, SonarGeometry

__all__ = ["bench_live_loop_latency", "bench_ros2_latency"]

_TIMEOUT_S = 2.0


def _ms(samples_s: list[float]) -> dict[str, float]:
    a = np.asarray(samples_s, dtype=np.float64) * 1e3
    return {
        "p50": float(np.percentile(a, 50)),
        "p99": float(np.percentile(a, 99)),
        "max": float(a.max()),
    }


def bench_ros2_latency(
    n_pings: int, progress: Callable[[str], None] | None = None, *, seed: int = 0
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
    from fewbeam._bench_cases import check

    if progress:
        progress(f"ROS 2 latency over loopback ({n_pings} pings)")
    geom = SonarGeometry.paper_9beam()
    domain = 200 + os.getpid() % 30
    ns = f"/fewbeam_bench_{os.getpid()}"
    beam = {"name": "B", "azimuth_width_deg": 10.0, "elevation_width_deg": 10.0}
    scfg = Ros2SonarConfig.model_validate(
        {"driver": "ros2", "topic": f"{ns}/sonar", "domain_id": domain, "beams": [beam]}
    )
    kcfg = Ros2SinkConfig(kind="ros2", namespace=ns, domain_id=domain)
    av = Avoider(geom)
    ctx = LiveContext(geom, (), time.time(), "bench")
    pings: queue.Queue[tuple[Event, float]] = queue.Queue()
    decisions: queue.Queue[tuple[Any, float]] = queue.Queue()
    source = Ros2SonarSource(scfg, geom)
    sink = Ros2Sink(kcfg)
    lease = DomainLease(domain, "127.0.0.1", "bench")
    lock = threading.Lock()
    alive: list[Any] = []
    try:
        from cyclonedds.core import Listener
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        source.start(ctx, lambda e: pings.put((e, time.perf_counter())))
        sink.open(ctx)
        p = lease.participant
        assert p is not None
        writer = DataWriter(
            p, Topic(p, dds_topic_name(scfg.topic), msgs.ProjectedSonarImage), qos=writer_qos()
        )

        def on_decision(reader: Any) -> None:
            with lock:
                for s in reader.take(16):
                    if isinstance(s, msgs.AvoidanceDecision):
                        decisions.put((s, time.perf_counter()))

        listener = Listener(on_data_available=on_decision)  # type: ignore[no-untyped-call]
        alive.append(  # cyclonedds deletes the reader with its Python object
            DataReader(
                p,
                Topic(p, dds_topic_name(sink.topic("decision")), msgs.AvoidanceDecision),
                qos=reader_qos(),
                listener=listener,
            )
        )
        rng = np.random.default_rng(seed)
        dirs = [msgs.Vector3(*map(float, d)) for d in body_to_sonar(geom.beam_unit_vectors_body)]
        ranges = [float(r) for r in geom.bin_centres_m]

        def image(k: int) -> tuple[msgs.ProjectedSonarImage, float]:
            t = ctx.unix_time(k * geom.ping_interval_s)
            level = rng.normal(60.0, 3.0, (geom.n_beams, geom.n_bins)).astype("<f4")
            sec, frac = divmod(t, 1.0)
            return (
                msgs.ProjectedSonarImage(
                    msgs.Header(msgs.Time(int(sec), int(frac * 1e9)), "sonar"),
                    msgs.PingInfo(),
                    dirs,
                    ranges,
                    msgs.SonarImageData(False, 8, geom.n_beams, level.T.tobytes()),  # type: ignore[arg-type]
                ),
                t,
            )

        # Discovery: resend until a ping gets through.
        deadline = time.monotonic() + 10.0
        while pings.empty() and time.monotonic() < deadline:
            writer.write(image(0)[0])
            time.sleep(0.02)
        check(not pings.empty(), "no ping reached Ros2SonarSource over loopback in 10 s")
        lat: list[float] = []
        part_in: list[float] = []
        part_step: list[float] = []
        part_out: list[float] = []
        k0 = 1
        warm = 20
        discovered = False
        for k in range(k0, k0 + warm + n_pings):
            while not pings.empty():
                pings.get_nowait()
            while not decisions.empty():
                decisions.get_nowait()
            msg, _ = image(k)
            t0 = time.perf_counter()
            writer.write(msg)
            ev, t1 = pings.get(timeout=_TIMEOUT_S)
            check(isinstance(ev, PingIn), f"ping {k} was rejected: {ev}")
            assert isinstance(ev, PingIn)
            d = av.step(Ping(ev.t_s, ev.level_db))
            t2 = time.perf_counter()
            out = LiveOutput(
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
            sink.publish(out)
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
                lat.append(t3 - t0)
                part_in.append(t1 - t0)
                part_step.append(t2 - t1)
                part_out.append(t3 - t2)
    finally:
        alive.clear()
        sink.close()
        source.stop()
        lease.release()
    latency = _ms(lat)
    interval_ms = geom.ping_interval_s * 1e3
    return {
        "latency_ms": latency,
        "ping_in_ms": _ms(part_in),
        "step_ms": _ms(part_step),
        "decision_out_ms": _ms(part_out),
        "ping_interval_ms": interval_ms,
        "margin": interval_ms / latency["p99"],
        "n_pings": n_pings,
    }


def bench_live_loop_latency(
    n_pings: int,
    progress: Callable[[str], None] | None = None,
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
    import tempfile
    from pathlib import Path

    from fewbeam._bench_cases import check
    from fewbeam.live._config import live_config_from_dict
    from fewbeam.live._loop import run_live

    if progress:
        progress(f"fewbeam live loop latency over loopback ROS 2 ({n_pings} pings)")
    domain = 170 + os.getpid() % 30
    ns = f"/fewbeam_loop_{os.getpid()}"
    geom = SonarGeometry.paper_9beam()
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
    cfg = live_config_from_dict(
        {
            "live": {"name": "bench", "ping_interval_s": interval_s, "event_log": None},
            "sonar": {"driver": "ros2", "topic": f"{ns}/sonar", "domain_id": domain,
                      "n_bins": geom.n_bins, "max_range_m": geom.max_range_m, "beams": beams},
            "sinks": [{"kind": "ros2", "namespace": ns, "domain_id": domain}],
        },
        "bench",
    )  # fmt: skip
    ready = threading.Event()
    stop = threading.Event()
    contexts: list[LiveContext] = []
    summaries: list[Any] = []
    errors: list[BaseException] = []
    lock = threading.Lock()

    def on_ready(ctx: LiveContext) -> None:
        contexts.append(ctx)
        ready.set()

    with tempfile.TemporaryDirectory(prefix="fewbeam-bench-") as tmp:

        def run() -> None:
            try:
                summaries.append(
                    run_live(cfg, run_dir=Path(tmp), stop=stop, source_name="bench",
                             on_ready=on_ready)
                )  # fmt: skip
            except BaseException as exc:  # reported below
                errors.append(exc)
                ready.set()

        thread = threading.Thread(target=run, name="fewbeam-bench-live", daemon=True)
        lease = DomainLease(domain, "127.0.0.1", "bench-loop")
        alive: list[Any] = []
        sent: dict[int, float] = {}
        received: dict[int, float] = {}
        answered = threading.Event()
        lost = 0
        try:
            from cyclonedds.core import Listener
            from cyclonedds.pub import DataWriter
            from cyclonedds.sub import DataReader
            from cyclonedds.topic import Topic

            thread.start()
            check(ready.wait(60.0) and not errors, f"the live loop did not start: {errors}")
            p = lease.participant
            assert p is not None
            writer = DataWriter(
                p, Topic(p, dds_topic_name(f"{ns}/sonar"), msgs.ProjectedSonarImage),
                qos=writer_qos(),
            )  # fmt: skip

            def key(stamp: Any) -> int:  # the ping's time to the millisecond
                return round((float(stamp.sec) + 1e-9 * float(stamp.nanosec)) * 1e3)

            def on_decision(reader: Any) -> None:
                now = time.perf_counter()
                with lock:
                    for s in reader.take(16):
                        if isinstance(s, msgs.AvoidanceDecision):
                            answered.set()
                            k = key(s.header.stamp)
                            if k in sent and k not in received:
                                received[k] = now - sent[k]

            alive.append(
                DataReader(
                    p, Topic(p, dds_topic_name(f"{ns}/decision"), msgs.AvoidanceDecision),
                    qos=reader_qos(), listener=Listener(on_data_available=on_decision),  # type: ignore[no-untyped-call]
                )
            )  # fmt: skip
            rng = np.random.default_rng(seed)
            dirs = [
                msgs.Vector3(*map(float, d)) for d in body_to_sonar(geom.beam_unit_vectors_body)
            ]
            ranges = [float(r) for r in geom.bin_centres_m]

            def image(t: float) -> msgs.ProjectedSonarImage:
                level = rng.normal(60.0, 3.0, (geom.n_beams, geom.n_bins)).astype("<f4")
                sec, frac = divmod(t, 1.0)
                return msgs.ProjectedSonarImage(
                    msgs.Header(msgs.Time(int(sec), int(frac * 1e9)), "sonar"), msgs.PingInfo(),
                    dirs, ranges,
                    msgs.SonarImageData(False, 8, geom.n_beams, level.T.tobytes()),  # type: ignore[arg-type]
                )  # fmt: skip

            def ping(timed: bool) -> None:
                t = round(time.time(), 3)  # a stamp to the millisecond: the decision's key
                msg = image(t)
                with lock:
                    if timed:
                        sent[round(t * 1e3)] = time.perf_counter()
                writer.write(msg)

            # Discovery: untimed pings until a decision comes back, then 20 more.
            deadline = time.monotonic() + 15.0
            while not answered.is_set() and time.monotonic() < deadline:
                ping(False)
                time.sleep(interval_s)
            check(answered.is_set(), "no decision came back through the live loop in 15 s")
            for _ in range(20):
                ping(False)
                time.sleep(interval_s)
            next_t = time.perf_counter()
            for _ in range(n_pings):
                next_t += interval_s
                ping(True)
                time.sleep(max(0.0, next_t - time.perf_counter()))
            deadline = time.monotonic() + _TIMEOUT_S
            while time.monotonic() < deadline:
                with lock:
                    if len(received) == len(sent):
                        break
                time.sleep(0.01)
            with lock:
                lat = list(received.values())
                lost = len(sent) - len(received)
            check(len(lat) > 0, "no decision came back through the live loop")
            check(
                lost <= max(1, n_pings // 100), f"{lost} of {n_pings} decisions did not come back"
            )
        finally:
            stop.set()
            thread.join(timeout=30.0)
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
        "late": summaries[0].n_late if summaries else None,
    }
