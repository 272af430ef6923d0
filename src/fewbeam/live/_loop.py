"""The live loop: events in, the avoider per ping, outputs to every sink, all of it logged.

One thread runs the avoider: sources emit into a bounded queue from their own threads,
the loop takes events in arrival order, runs :meth:`fewbeam.Avoider.step` on each ping
with the latest navigation, turns the decision into set-points and publishes one
:class:`LiveOutput` to every sink. Deadlines are kept on the monotonic clock:

- **Sonar lost**: no ping for longer than ``live.sonar_timeout_s`` → ``SONAR_LOST`` and the
  *safe command* (``live.safe_command``; docs/live.md), repeated once per ping interval
  until a ping arrives again.
- **Navigation lost**: no navigation sample for ``live.nav_timeout_s`` (when a navigation
  source is configured) → ``NAV_LOST`` on every output (the avoider itself widens its
  motion model on stale navigation).
- **Late**: a decision leaving more than one ping interval after its ping arrived → ``LATE``.

Nothing a source, a sink or the avoider meets at run time stops the loop: a sink's
exception is flagged (``SINK_FAILED``) and logged, a malformed message is flagged
(``INPUT_REJECTED``) and logged. The loop stops when ``stop`` is set (SIGINT in the CLI),
when every source is finished (a replayed log), or at ``max_pings`` / ``max_s``; then it
stops the sources, writes the rest of the run log, closes the sinks and the event log.
"""

from __future__ import annotations

import contextlib
import json
import math
import queue
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import IO, Any

import numpy as np

from fewbeam import __version__
from fewbeam.avoider import Avoider, AvoiderConfig, Decision
from fewbeam.errors import FewbeamError
from fewbeam.health import HEALTH_FLAG_NAMES, HealthFlag
from fewbeam.io import Provenance, RunLogAppender
from fewbeam.live._build import build_sinks, build_sources
from fewbeam.live._config import LiveConfig, NoNavConfig, ReplaySonarConfig, build_live_geometry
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
from fewbeam.scenario import AvoiderTables, build_avoider_config, build_helm
from fewbeam.sonar import Ping, SonarGeometry
from fewbeam.vehicle import AvoidanceHelm, Setpoints, VehicleState

__all__ = ["LiveSummary", "live_avoider_config", "run_live"]

#: Events the queue holds before the oldest ping is dropped (the loop is far behind).
QUEUE_SIZE = 1000
#: The action name of the safe command in outputs and the event log.
SAFE_ACTION = "safe"
#: The dynamics step of the trajectory derivation (s), as a scenario's default.
DYNAMICS_STEP_S = 0.02


@dataclass
class LiveSummary:
    """What a live run did (printed by the CLI, written to the event log at the end)."""

    run_dir: Path
    log_path: Path | None
    event_log_path: Path | None
    n_pings: int = 0
    n_decisions: int = 0
    n_takeover: int = 0
    n_nav: int = 0
    n_input_faults: int = 0
    n_sink_failures: int = 0
    n_safe_commands: int = 0
    n_late: int = 0
    n_dropped: int = 0
    actions: dict[str, int] = field(default_factory=dict)
    latency_s: list[float] = field(default_factory=list, repr=False)
    stopped_by: str = ""

    def latency_percentiles_ms(self) -> dict[str, float]:
        """Ping received → output published, p50 and p99 (ms); NaN without decisions."""
        if not self.latency_s:
            return {"p50": math.nan, "p99": math.nan}
        lat = 1e3 * np.asarray(self.latency_s)
        return {"p50": float(np.percentile(lat, 50)), "p99": float(np.percentile(lat, 99))}

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "run_dir": str(self.run_dir),
            "log": None if self.log_path is None else str(self.log_path),
            "event_log": None if self.event_log_path is None else str(self.event_log_path),
            "pings": self.n_pings,
            "decisions": self.n_decisions,
            "takeover_pings": self.n_takeover,
            "navigation_samples": self.n_nav,
            "input_faults": self.n_input_faults,
            "sink_failures": self.n_sink_failures,
            "safe_commands": self.n_safe_commands,
            "late_decisions": self.n_late,
            "dropped_events": self.n_dropped,
            "actions": dict(self.actions),
            "latency_ms": self.latency_percentiles_ms(),
            "stopped_by": self.stopped_by,
        }


def _tables(cfg: LiveConfig, source: str) -> AvoiderTables:
    return AvoiderTables(
        avoider=cfg.avoider,
        vehicle=cfg.vehicle,
        helm=cfg.helm,
        speed_mps=cfg.live.speed_mps,
        seed=cfg.live.seed,
        ping_interval_s=cfg.live.ping_interval_s,
        dynamics_step_s=min(DYNAMICS_STEP_S, cfg.live.ping_interval_s),
        source=source,
    )


def live_avoider_config(cfg: LiveConfig, source: str = "<live>") -> AvoiderConfig:
    """The avoider the file's ``[avoider]``, ``[vehicle]`` and ``[helm]`` tables describe.

    Raises
    ------
    ConfigError
        A value the physics rejects, naming the file and the table.
    """
    return build_avoider_config(_tables(cfg, source))


class _EventLog:
    """The JSON-lines event log: start, faults, takeovers and releases, the end."""

    def __init__(self, path: Path | None) -> None:
        self.path = path
        self._file: IO[str] | None = None
        if path is not None:
            self._file = path.open("a", encoding="utf-8")

    def write(self, kind: str, t_s: float | None, **fields: Any) -> None:
        if self._file is None:
            return
        line = {"event": kind, "t_s": t_s, "wall_utc": datetime.now(UTC).isoformat(), **fields}
        self._file.write(json.dumps(line, default=_event_default, allow_nan=True) + "\n")
        self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def _event_default(value: object) -> object:
    """What JSON cannot write in an event line, for people to read: numpy scalars as numbers,
    paths as text, anything else as its repr (settings go through fewbeam.settings)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return repr(value)


def _flag_names(flags: int, kind: type[HealthFlag] | type[LiveFlag]) -> list[str]:
    return [f.name for f in kind if f and f.name and int(flags) & int(f)]


class _LogWriter:
    """The run log on a thread of its own, so a block's write never delays a decision.

    Calls are queued in order; a failure is kept and reported by :meth:`take_error`, and
    the writer goes on with the next rows.
    """

    def __init__(self, appender: RunLogAppender) -> None:
        self.appender = appender
        self._queue: queue.Queue[tuple[str, tuple[Any, ...], dict[str, Any]] | None] = queue.Queue()
        self._errors: list[str] = []
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, name="fewbeam-runlog", daemon=True)
        self._thread.start()

    def add_ping(self, *args: Any, **kwargs: Any) -> None:
        self._queue.put(("add_ping", args, kwargs))

    def add_nav(self, *args: Any, **kwargs: Any) -> None:
        self._queue.put(("add_nav", args, kwargs))

    def take_error(self) -> str | None:
        """The first failure since the last call, if any."""
        with self._lock:
            if not self._errors:
                return None
            first = self._errors[0]
            self._errors.clear()
            return first

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            name, args, kwargs = item
            try:
                getattr(self.appender, name)(*args, **kwargs)
            except (FewbeamError, OSError) as exc:
                with self._lock:
                    self._errors.append(f"run log: {exc}")

    def close(self) -> None:
        """Write everything queued, then the last block; waits for the writer."""
        self._queue.put(None)
        self._thread.join()
        try:
            self.appender.close()
        except (FewbeamError, OSError) as exc:
            with self._lock:
                self._errors.append(f"run log: {exc}")


class _Helm:
    """Set-points while fewbeam commands: the closed loop's helm rule, and the safe command."""

    def __init__(self, helm: AvoidanceHelm, cfg: LiveConfig) -> None:
        self.helm = helm
        self.speed_mps = cfg.live.speed_mps
        self.safe = cfg.live.safe_command
        self._held: tuple[float, float] | None = None

    @staticmethod
    def _attitude(nav: NavIn | None) -> tuple[float, float] | None:
        n = None if nav is None else nav.nav
        if n is None or n.heading_rad is None or n.depth_m is None:
            return None
        return n.heading_rad, n.depth_m

    def decision(self, d: Decision, nav: NavIn | None) -> tuple[Setpoints | None, str | None]:
        """The helm's set-points for a decision (``None`` unless it took over)."""
        self._held = None
        if not d.takeover:
            self.helm.reset()
            return None, None
        att = self._attitude(nav)
        if att is None:
            return None, "no heading and depth in the navigation: no set-points, action only"
        heading, depth = att
        speed = nav.nav.speed_mps if nav is not None and nav.nav.speed_mps is not None else 0.0
        state = VehicleState.initial([0.0, 0.0, depth], heading, max(speed, 0.0))
        mission = Setpoints(heading_rad=heading, depth_m=depth, speed_mps=self.speed_mps)
        altitude = nav.nav.altitude_m if nav is not None else None
        return self.helm.setpoints(mission, state, d.action, True, altitude_m=altitude), None

    def safe_command(self, nav: NavIn | None) -> tuple[Setpoints | None, str | None]:
        """``stop``: speed 0, heading and depth held; ``surface``: speed 0, depth 0."""
        self.helm.reset()
        if self._held is None:
            self._held = self._attitude(nav)
        if self._held is None:
            return (
                None,
                "no heading and depth in the navigation: the safe command has no set-points",
            )
        heading, depth = self._held
        if self.safe == "surface":
            depth = 0.0
        return Setpoints(heading_rad=heading, depth_m=depth, speed_mps=0.0), None


class _Loop:
    def __init__(
        self,
        cfg: LiveConfig,
        geometry: SonarGeometry,
        avoider_config: AvoiderConfig,
        sources: Sequence[Source],
        sinks: Sequence[Sink],
        run_dir: Path,
        *,
        source_name: str,
        epoch_s: float,
    ) -> None:
        self.cfg = cfg
        self.live = cfg.live
        self.geometry = geometry
        self.avoider = Avoider(geometry, avoider_config)
        self.actions = tuple(avoider_config.decision.actions)
        self.sources = list(sources)
        self.sinks = list(sinks)
        self.context = LiveContext(geometry, self.actions, epoch_s, cfg.live.name)
        self.helm = _Helm(build_helm(_tables(cfg, source_name)), cfg)
        self.queue: queue.Queue[Event] = queue.Queue(maxsize=QUEUE_SIZE)
        self.wants_map = any(s.wants_map for s in self.sinks)
        self.has_nav_source = not isinstance(cfg.navigation, NoNavConfig)
        log_path = _resolve(run_dir, self.live.log)
        events_path = None if not self.live.event_log else _resolve(run_dir, self.live.event_log)
        self.summary = LiveSummary(run_dir, log_path, events_path)
        created = datetime.fromtimestamp(epoch_s, UTC).isoformat()
        self.appender = RunLogAppender(
            log_path,
            geometry,
            Provenance(
                fewbeam_version=__version__,
                source=f"fewbeam live {cfg.live.name} ({source_name})",
                created_utc=created,
                configuration_json=json.dumps(cfg.model_dump(mode="json"), sort_keys=True),
                notes=(f"run clock t = 0 at {created}",),
            ),
            action_names=self.actions,
            health_flag_names=HEALTH_FLAG_NAMES,
            settings_json=avoider_config.to_json(),
            flush_every=self.live.flush_every_pings,
        )
        self.log = _LogWriter(self.appender)
        self.events = _EventLog(events_path)
        self.nav: NavIn | None = None
        self.pending = LiveFlag.OK
        self.pending_messages: list[str] = []
        self.last_arrival_rx = time.monotonic()
        self.last_nav_rx: float | None = None
        self.sonar_lost = False
        self.next_safe_rx = 0.0
        self.last_state: tuple[bool, str, int, int] | None = None
        self.sink_problems: list[str | None] = [None] * len(self.sinks)
        self._lock = threading.Lock()

    def warm_up(self) -> None:
        """Build the motion operators of the nominal ping interval and speed, then forget.

        The first steps of a new avoider build the translation operators of the
        displacements they meet (over a second each on a small board); done here, before
        the sources start, the first real ping is decided in the usual few milliseconds.
        """
        dt, speed = self.live.ping_interval_s, self.live.speed_mps
        shape = (self.geometry.n_beams, self.geometry.n_bins)
        empty = np.full(shape, np.nan)
        # Background-like pings (a fixed seed: the warm-up is the same every run) past the
        # background's warm-up, so that the update and the decision run once too, with and
        # without navigation (its wide distribution).
        rng = np.random.default_rng(0)
        cfg = self.avoider.config
        n = cfg.background_min_pings + 4
        t = 0.0
        for k in range(2 * n):
            t += dt
            nav = NavState(t_s=t, speed_mps=speed) if k < n else None
            levels = 60.0 + 10.0 * np.log10(rng.standard_exponential(shape))
            self.avoider.step(Ping(t, levels), nav)
        # A live ping clock jitters by milliseconds: the intervals two quanta either side
        # of the nominal one, each twice in a row (the second caches the averaged operator),
        # with and without navigation.
        for j in (-1, 1, -2, 2):
            for nav_known in (True, False):
                for _ in range(2):
                    t += dt + j * cfg.interval_quantum_s
                    nav = NavState(t_s=t, speed_mps=speed) if nav_known else None
                    self.avoider.step(Ping(t, empty), nav)
        self.avoider.reset()
        # The first block of the run log imports xarray and netCDF4 and registers their
        # backends: seconds holding the interpreter, which would stall the decisions then.
        with tempfile.TemporaryDirectory(prefix=".fewbeam-warm-", dir=self.summary.run_dir) as d:
            probe = RunLogAppender(
                Path(d) / "warm.nc",
                self.geometry,
                self.appender.provenance,
                action_names=self.actions,
                health_flag_names=HEALTH_FLAG_NAMES,
                flush_every=1,
            )
            n = len(self.actions)
            for k in range(2):  # the first block, then an append
                probe.add_ping(k * dt, empty, action=self.actions[0], takeover=False,
                               best_action=self.actions[0], collision_probability=[0.0] * n,
                               expected_loss=[0.0] * n, health=0)  # fmt: skip
            probe.close()

    # ---------------------------------------------------------------- input
    def emit(self, event: Event) -> None:
        """Called by the sources' threads."""
        if isinstance(event, PingIn):
            self.last_arrival_rx = time.monotonic()  # a float store: atomic in CPython
        try:
            self.queue.put_nowait(event)
        except queue.Full:
            with self._lock:
                self.summary.n_dropped += 1
                with contextlib.suppress(queue.Empty):
                    self.queue.get_nowait()  # drop the oldest: the newest ping matters most
                with contextlib.suppress(queue.Full):
                    self.queue.put_nowait(event)

    # ----------------------------------------------------------------- run
    def run(self, stop: threading.Event, max_pings: int | None, max_s: float | None) -> LiveSummary:
        started = time.monotonic()
        self.events.write("start", 0.0, config=self.cfg.model_dump(mode="json"))
        try:
            self.warm_up()
            for sink in self.sinks:
                sink.open(self.context)
            for src in self.sources:
                src.start(self.context, self.emit)
            self.last_arrival_rx = time.monotonic()
            while True:
                if stop.is_set():
                    self.summary.stopped_by = "stop requested"
                    break
                if max_pings is not None and self.summary.n_pings >= max_pings:
                    self.summary.stopped_by = f"{max_pings} pings"
                    break
                if max_s is not None and time.monotonic() - started >= max_s:
                    self.summary.stopped_by = f"{max_s:g} s"
                    break
                try:
                    event = self.queue.get(timeout=self._timeout())
                except queue.Empty:
                    event = None
                if event is not None:
                    self._handle(event)
                if self.queue.empty() and self.sources and all(s.finished for s in self.sources):
                    # Drain what arrived between the check and the end.
                    while not self.queue.empty():
                        self._handle(self.queue.get_nowait())
                    self.summary.stopped_by = "end of the recording"
                    break
                if self.queue.empty():  # a ping waiting in the queue is not a lost sonar
                    self._deadlines()
        finally:
            self._shutdown()
        return self.summary

    def _timeout(self) -> float:
        now = time.monotonic()
        if self.sonar_lost:
            return max(0.0, min(self.next_safe_rx - now, self.live.ping_interval_s))
        return max(0.005, min(self.last_arrival_rx + self.live.sonar_timeout_s - now, 0.1))

    def _handle(self, event: Event) -> None:
        if isinstance(event, PingIn):
            self._ping(event)
        elif isinstance(event, NavIn):
            self._navigation(event)
        elif isinstance(event, InputFault):
            self.summary.n_input_faults += 1
            self.pending |= LiveFlag.INPUT_REJECTED
            line = f"{event.source}: {event.message}"
            self.pending_messages.append(line)
            self.events.write(
                "input_rejected", self._now(), source=event.source, message=event.message
            )

    def _now(self) -> float:
        return self.context.run_time(time.time())

    def _navigation(self, event: NavIn) -> None:
        self.summary.n_nav += 1
        if self.nav is not None and event.nav.t_s < self.nav.nav.t_s:
            self.pending |= LiveFlag.INPUT_REJECTED
            msg = f"{event.source}: navigation at t = {event.nav.t_s:.3f} s older than the last"
            self.pending_messages.append(msg)
            return
        self.nav = event
        self.last_nav_rx = event.received_s if math.isfinite(event.received_s) else time.monotonic()
        n = event.nav
        self.log.add_nav(
            n.t_s,
            north_m=event.north_m,
            east_m=event.east_m,
            depth_m=n.depth_m,
            roll_rad=event.roll_rad,
            pitch_rad=n.pitch_rad,
            heading_rad=n.heading_rad,
            speed_mps=n.speed_mps,
            sway_mps=n.sway_mps,
            heave_mps=n.heave_mps,
            yaw_rate_rps=n.yaw_rate_rps,
            pitch_rate_rps=n.pitch_rate_rps,
            altitude_m=n.altitude_m,
        )

    def _ping(self, event: PingIn) -> None:
        received = event.received_s if math.isfinite(event.received_s) else time.monotonic()
        self.summary.n_pings += 1
        try:
            ping: Ping | object = Ping(event.t_s, event.level_db)
        except FewbeamError:
            ping = event.level_db  # the avoider reports it (PING_MALFORMED)
        nav = None if self.nav is None else self.nav.nav
        d = self.avoider.step(ping, nav)
        flags = self._live_flags()
        if d.health.flags & HealthFlag.TIME_BACKWARDS:
            flags |= LiveFlag.OUT_OF_ORDER
        if self.sonar_lost:
            self.sonar_lost = False
            self.events.write("sonar_back", event.t_s)
        setpoints, note = self.helm.decision(d, self.nav)
        messages = list(d.health.messages) + self.pending_messages + ([note] if note else [])
        out = self._output(event.t_s, d, d.takeover, d.action, setpoints, flags, messages, event)
        self.summary.n_decisions += 1
        self.summary.n_takeover += int(d.takeover)
        self.summary.actions[d.action] = self.summary.actions.get(d.action, 0) + 1
        self._record(event, d)
        self._publish(out)
        latency = time.monotonic() - received
        self.summary.latency_s.append(latency)
        if latency > self.live.ping_interval_s:
            self.summary.n_late += 1
            self.pending |= LiveFlag.LATE
            self.pending_messages.append(
                f"decision at t = {event.t_s:.3f} s left {1e3 * latency:.0f} ms after its ping"
            )
        self._log_change(out)

    def _live_flags(self) -> LiveFlag:
        flags = self.pending
        if self.has_nav_source and (
            self.last_nav_rx is None
            or time.monotonic() - self.last_nav_rx > self.live.nav_timeout_s
        ):
            flags |= LiveFlag.NAV_LOST
        return flags

    def _output(
        self,
        t_s: float,
        d: Decision | None,
        in_control: bool,
        action: str,
        setpoints: Setpoints | None,
        flags: LiveFlag,
        messages: list[str],
        ping: PingIn | None,
    ) -> LiveOutput:
        occupancy = None
        if self.wants_map:
            occupancy = {k: v.copy() for k, v in self.avoider.occupancy().items()}
        self.pending = LiveFlag.OK
        self.pending_messages = []
        return LiveOutput(
            t_s=t_s,
            decision=d,
            in_control=in_control,
            action=action,
            setpoints=setpoints,
            risk={} if d is None else dict(d.collision_probability),
            health_flags=0 if d is None else int(d.health.flags),
            live_flags=flags,
            messages=tuple(messages),
            ping=ping,
            nav=self.nav,
            occupancy=occupancy,
            latency_s=math.nan if ping is None else time.monotonic() - ping.received_s,
        )

    def _record(self, event: PingIn, d: Decision) -> None:
        self.log.add_ping(
            event.t_s,
            event.level_db,
            action=d.action,
            takeover=d.takeover,
            best_action=d.best_action,
            collision_probability=[d.collision_probability.get(a, math.nan) for a in self.actions],
            expected_loss=[d.expected_loss.get(a, math.nan) for a in self.actions],
            health=int(d.health.flags),
        )
        error = self.log.take_error()
        if error is not None:
            # The disk is full or the file went away: keep deciding, say so everywhere.
            self.pending_messages.append(error)
            self.events.write("log_failed", event.t_s, message=error)

    def _publish(self, out: LiveOutput) -> None:
        for k, sink in enumerate(self.sinks):
            try:
                sink.publish(out)
                problem = sink.problem()
            except Exception as exc:  # a sink never stops the avoider
                self.summary.n_sink_failures += 1
                problem = f"{type(exc).__name__}: {exc}"
            if problem is None:
                self.sink_problems[k] = None
                continue
            self.pending |= LiveFlag.SINK_FAILED
            msg = f"sink {sink.name}: {problem}"
            self.pending_messages.append(msg)
            if self.sink_problems[k] != problem:
                self.sink_problems[k] = problem
                self.events.write("sink_failed", out.t_s, sink=sink.name, message=msg)

    def _deadlines(self) -> None:
        now = time.monotonic()
        silent = now - self.last_arrival_rx
        if silent <= self.live.sonar_timeout_s:
            return
        if not self.sonar_lost:
            self.sonar_lost = True
            self.next_safe_rx = now
            self.events.write(
                "sonar_lost", self._now(), silent_s=silent, safe_command=self.live.safe_command
            )
        if now < self.next_safe_rx:
            return
        self.next_safe_rx = now + self.live.ping_interval_s
        setpoints, note = self.helm.safe_command(self.nav)
        flags = self._live_flags() | LiveFlag.SONAR_LOST
        messages = [
            f"no usable ping for {silent:.1f} s (limit {self.live.sonar_timeout_s:g} s): "
            f"safe command {self.live.safe_command!r}",
            *self.pending_messages,
        ] + ([note] if note else [])
        out = self._output(self._now(), None, True, SAFE_ACTION, setpoints, flags, messages, None)
        self.summary.n_safe_commands += 1
        self._publish(out)
        self._log_change(out)

    def _log_change(self, out: LiveOutput) -> None:
        """Write an output to the event log when control, action or health changed."""
        state = (out.in_control, out.action, out.health_flags, int(out.live_flags))
        if state == self.last_state:
            return
        self.last_state = state
        self.events.write(
            "output",
            out.t_s,
            in_control=out.in_control,
            action=out.action,
            risk=out.risk,
            health=_flag_names(out.health_flags, HealthFlag),
            live=_flag_names(int(out.live_flags), LiveFlag),
            messages=list(out.messages),
            setpoints=None
            if out.setpoints is None
            else {
                "heading_rad": out.setpoints.heading_rad,
                "depth_m": out.setpoints.depth_m,
                "speed_mps": out.setpoints.speed_mps,
            },
        )

    def _shutdown(self) -> None:
        for src in self.sources:
            try:
                src.stop()
            except Exception as exc:
                self.events.write(
                    "source_stop_failed", self._now(), source=src.name, message=str(exc)
                )
        # What arrived before the sources stopped is still decided on and logged.
        while True:
            try:
                event = self.queue.get_nowait()
            except queue.Empty:
                break
            if isinstance(event, PingIn | NavIn):
                self._handle(event)
        self.log.close()
        error = self.log.take_error()
        if error is not None:
            self.events.write("log_failed", self._now(), message=error)
        if self.appender.n_written == 0:
            self.summary.log_path = None
        for sink in self.sinks:
            try:
                sink.close()
            except Exception as exc:
                self.events.write(
                    "sink_close_failed", self._now(), sink=sink.name, message=str(exc)
                )
        self.events.write("stop", self._now(), summary=self.summary.as_dict())
        self.events.close()


def _resolve(run_dir: Path, path: str) -> Path:
    p = Path(path)
    return p if p.is_absolute() else run_dir / p


def run_live(
    cfg: LiveConfig,
    *,
    run_dir: Path,
    config_dir: Path | None = None,
    stop: threading.Event | None = None,
    max_pings: int | None = None,
    max_s: float | None = None,
    sources: Sequence[Source] | None = None,
    sinks: Sequence[Sink] | None = None,
    source_name: str = "<live>",
    on_ready: Callable[[LiveContext], None] | None = None,
) -> LiveSummary:
    """Run the avoider live until ``stop`` is set, the recording ends, or a limit is hit.

    Parameters
    ----------
    cfg
        The validated configuration.
    run_dir
        Where the run log, the event log and the sinks' files go (created).
    config_dir
        Where relative paths of the sources (a replayed log) are found; ``run_dir`` if
        omitted.
    stop
        Set it (from a signal handler or another thread) for a clean stop.
    max_pings, max_s
        Stop after this many pings or seconds.
    sources, sinks
        Instead of the configured ones (tests, embedding); the configured ones if omitted.
    source_name
        The configuration file's name, for messages and the log's provenance.
    on_ready
        Called with the context once everything is built, before sources start.

    Returns
    -------
    LiveSummary

    Raises
    ------
    ConfigError
        The avoider cannot be built from the file.
    InputError, FileFormatError
        A replayed recording is missing or unreadable.
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    base = Path(config_dir) if config_dir is not None else run_dir
    avoider_config = live_avoider_config(cfg, source_name)
    if sources is None:
        geometry, sources = build_sources(cfg, base)
    elif isinstance(cfg.sonar, ReplaySonarConfig):
        geometry = next(s.geometry for s in sources if hasattr(s, "geometry"))  # type: ignore[attr-defined]
    else:
        geometry = build_live_geometry(cfg)
    if sinks is None:
        sinks = build_sinks(cfg, run_dir)
    loop = _Loop(
        cfg,
        geometry,
        avoider_config,
        sources,
        sinks,
        run_dir,
        source_name=source_name,
        epoch_s=time.time(),
    )
    if on_ready is not None:
        on_ready(loop.context)
    return loop.run(stop or threading.Event(), max_pings, max_s)
