"""The closed loop: vehicle → sonar simulation → avoider → autopilot, at the ping rate.

One iteration per ping interval ``Δt``:

1. the sonar's pose is taken from the vehicle state (the sonar sits at the nose);
2. the simulator synthesises the ping the sonar would record there (expected levels of the
   world's targets, reverberation and noise, then fading, from the sonar's generator);
3. navigation is read from the true state with the navigation system's noise;
4. the avoider steps (propagate → update → choose) with the direction to the active
   waypoint;
5. the helm turns the decision into set-points (the mission's LOS guidance when the avoider
   does not take over), and the vehicle's dynamics run for ``Δt`` at their own smaller step.

Everything is recorded (:class:`_Recorder`); the metrics are computed from the records
(:mod:`._metrics`).
Randomness comes from one ``numpy.random.SeedSequence`` spawned into independent streams
for the world, the sonar's fading, the vehicle's process noise and the navigation noise.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

from fewbeam.avoider import Avoider, AvoiderConfig, Decision
from fewbeam.errors import ConfigError
from fewbeam.navigation import NavState
from fewbeam.rotation import rotation_body2ned
from fewbeam.simulate import PingSimulator, Pose, SonarAcoustics
from fewbeam.sonar import Ping, SonarGeometry
from fewbeam.threshold import ThresholdAvoider, ThresholdConfig
from fewbeam.vehicle import (
    AvoidanceHelm,
    LOSGuidance,
    Mission,
    Setpoints,
    Vehicle,
    VehicleState,
    avoider_waypoint,
)
from fewbeam.world import World

__all__ = ["NavigationNoise", "RunRecord", "RunSetup", "run_closed_loop"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class NavigationNoise:
    """One-sigma errors of the vehicle's navigation as the avoider receives it.

    The avoider is told these spreads (``NavState.*_std``) along with the values.
    Defaults are those of a small AUV with a DVL and a MEMS gyro.
    """

    speed_std_mps: float = 0.05
    rate_std_rps: float = math.radians(0.5)
    heading_std_rad: float = math.radians(1.0)
    depth_std_m: float = 0.05


@dataclass(frozen=True)
class RunSetup:
    """Everything a closed-loop run needs, already built and validated.

    Parameters
    ----------
    name
        Scenario name (for provenance).
    seed
        Master seed; the run's streams are spawned from it.
    geometry, acoustics
        The sonar.
    world
        The lake with its targets and boats.
    vehicle
        The dynamics (kinematic or 6-DOF with autopilots).
    initial_state
        Where the vehicle starts.
    mission
        Waypoints, speed and acceptance radius.
    avoider
        The avoider's settings.
    duration_s
        Longest mission time (s); the run ends earlier when the mission completes.
    dynamics_step_s
        Integration step of the vehicle (s), at most the ping interval.
    hull_radius_m, hull_length_m
        The hull as a capsule, for collisions and clearance.
    lookahead_m
        LOS guidance look-ahead distance (m).
    helm
        Turns avoidance actions into set-points.
    navigation_noise
        Errors of the navigation the avoider receives.
    corridor_half_width_m
        A takeover with no target within this distance of the vehicle's forward axis (and
        within the sonar's range ahead) counts as a false alarm.
    configuration_json
        The validated configuration, for the run log's provenance.
    threshold
        When set, the closed loop flies the hand-written threshold avoider
        (:class:`fewbeam.threshold.ThresholdAvoider`) with these settings instead of
        :class:`fewbeam.Avoider`; ``avoider`` then only says where the background comes
        from (``background``) and names the actions of the records.
    cross_beam_fading
        The simulator's fading across beams (:class:`fewbeam.simulate.PingSimulator`):
        ``"correlated"`` (overlapping beams fade together) or ``"independent"``.
    """

    name: str
    seed: int
    geometry: SonarGeometry
    acoustics: SonarAcoustics
    world: World
    vehicle: Vehicle
    initial_state: VehicleState
    mission: Mission
    avoider: AvoiderConfig = field(default_factory=AvoiderConfig)
    duration_s: float = 300.0
    dynamics_step_s: float = 0.05
    hull_radius_m: float = 0.16
    hull_length_m: float = 1.6
    lookahead_m: float = 10.0
    helm: AvoidanceHelm = field(default_factory=AvoidanceHelm)
    navigation_noise: NavigationNoise = field(default_factory=NavigationNoise)
    corridor_half_width_m: float = 10.0
    configuration_json: str = "{}"
    threshold: ThresholdConfig | None = None
    cross_beam_fading: Literal["correlated", "independent"] = "correlated"

    def __post_init__(self) -> None:
        interval = self.geometry.ping_interval_s
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise ConfigError(f"must be > 0 s, got {self.duration_s!r}", key="duration_s")
        if not 0 < self.dynamics_step_s <= interval:
            raise ConfigError(
                f"must be in (0, ping interval = {interval:g} s], got {self.dynamics_step_s!r}",
                key="dynamics_step_s",
            )


@dataclass
class RunRecord:
    """What a closed-loop run recorded, ping by ping (arrays over pings first)."""

    setup: RunSetup
    ping_time_s: FloatArray
    level_db: FloatArray  # (n_pings, n_beams, n_bins)
    position_ned_m: FloatArray  # (n_pings, 3), vehicle centre
    euler_rad: FloatArray  # (n_pings, 3) roll, pitch, yaw
    velocity_body_mps: FloatArray  # (n_pings, 3)
    rates_body_rps: FloatArray  # (n_pings, 3)
    altitude_m: FloatArray  # (n_pings,)
    decisions: list[Decision]
    target_position_ned_m: FloatArray  # (n_pings, n_targets, 3)
    target_clearance_m: FloatArray  # (n_pings, n_targets)
    seafloor_clearance_m: FloatArray  # (n_pings,)
    waypoint_index: npt.NDArray[np.int64]  # (n_pings,)
    mission_completed: bool
    completion_time_s: float | None
    closest_approach_index: int
    closest_approach_occupancy: dict[str, FloatArray]
    action_names: tuple[str, ...]

    @property
    def n_pings(self) -> int:
        """Number of pings."""
        return len(self.ping_time_s)

    @property
    def clearance_m(self) -> FloatArray:
        """Clearance to the nearest target per ping (inf when there are no targets)."""
        if self.target_clearance_m.shape[1] == 0:
            return np.full(self.n_pings, np.inf)
        out: FloatArray = self.target_clearance_m.min(axis=1)
        return out


def _sonar_pose(state: VehicleState, hull_length_m: float) -> Pose:
    """The sonar at the nose of the hull, with the vehicle's attitude."""
    roll, pitch, yaw = (float(a) for a in state.euler_rad)
    nose_body = np.array([0.5 * hull_length_m, 0.0, 0.0])
    r_b2n = rotation_body2ned(roll, pitch, yaw)
    return Pose(state.position_ned_m + r_b2n @ nose_body, roll, pitch, yaw)


def _navigation(
    state: VehicleState, altitude_m: float, noise: NavigationNoise, rng: np.random.Generator
) -> NavState:
    """What the navigation system reports: the true state plus its errors."""
    e = rng.standard_normal(6)
    u, v, w = (float(x) for x in state.velocity_body_mps)
    _, q, r = (float(x) for x in state.rates_body_rps)
    return NavState(
        t_s=state.t_s,
        speed_mps=u + noise.speed_std_mps * e[0],
        sway_mps=v + noise.speed_std_mps * e[1],
        heave_mps=w + noise.speed_std_mps * e[2],
        yaw_rate_rps=r + noise.rate_std_rps * e[3],
        pitch_rate_rps=q + noise.rate_std_rps * e[4],
        heading_rad=state.heading_rad + noise.heading_std_rad * e[5],
        pitch_rad=state.pitch_rad,
        depth_m=state.depth_m,
        altitude_m=altitude_m,
        speed_std_mps=noise.speed_std_mps,
        sway_std_mps=noise.speed_std_mps,
        heave_std_mps=noise.speed_std_mps,
        yaw_rate_std_rps=noise.rate_std_rps,
        pitch_rate_std_rps=noise.rate_std_rps,
    )


class _Recorder:
    """The closed loop's records, ping by ping; :meth:`finish` builds the :class:`RunRecord`.

    Besides what the vehicle and the sonar did, it keeps the truth the metrics need: where
    the targets were, the hull's clearance to each and to the seafloor, and the avoider's
    occupancy at the closest approach (or at the end, when there are no targets).
    """

    def __init__(self, setup: RunSetup, n_max: int) -> None:
        geometry, n_t = setup.geometry, len(setup.world.targets)
        self._setup = setup
        self._n = 0
        self._t = np.empty(n_max)
        self._levels = np.empty((n_max, geometry.n_beams, geometry.n_bins))
        self._pos = np.empty((n_max, 3))
        self._eul = np.empty((n_max, 3))
        self._vel = np.empty((n_max, 3))
        self._rates = np.empty((n_max, 3))
        self._alt = np.empty(n_max)
        self._tgt = np.empty((n_max, n_t, 3))
        self._tclear = np.empty((n_max, n_t))
        self._sclear = np.empty(n_max)
        self._wp_index = np.empty(n_max, dtype=np.int64)
        self._decisions: list[Decision] = []
        self._best_clear = math.inf
        self._best_index = 0
        self._best_occ: dict[str, FloatArray] = {}

    def record(
        self,
        t_s: float,
        state: VehicleState,
        ping: Ping,
        altitude_m: float,
        decision: Decision,
        waypoint_index: int,
        occupancy: Callable[[], Mapping[str, FloatArray]],
    ) -> None:
        """Record one ping: the state it was sent from, what came back, what was decided.

        ``occupancy`` is called (and its grids kept as float32) only when the hull is
        closer to a target than at any ping before.
        """
        setup, world, n = self._setup, self._setup.world, self._n
        clearance = world.clearance_m(
            state.position_ned_m,
            setup.hull_radius_m,
            t_s=t_s,
            hull_length_m=setup.hull_length_m,
            heading_rad=state.heading_rad,
            pitch_rad=state.pitch_rad,
        )
        self._t[n] = t_s
        self._levels[n] = ping.level_db
        self._pos[n], self._eul[n] = state.position_ned_m, state.euler_rad
        self._vel[n], self._rates[n] = state.velocity_body_mps, state.rates_body_rps
        self._alt[n] = altitude_m
        for k, target in enumerate(world.targets):
            self._tgt[n, k] = target.centre_at(t_s)
        self._tclear[n] = clearance
        self._sclear[n] = world.seafloor_clearance_m(state.position_ned_m, setup.hull_radius_m)
        self._wp_index[n] = waypoint_index
        self._decisions.append(decision)
        nearest = float(clearance.min()) if len(world.targets) else math.inf
        if nearest < self._best_clear:
            self._best_clear, self._best_index = nearest, n
            self._best_occ = _float32_grids(occupancy())
        self._n = n + 1

    def finish(
        self,
        completion_time_s: float | None,
        occupancy: Callable[[], Mapping[str, FloatArray]],
    ) -> RunRecord:
        """The run's record: the pings recorded so far, trimmed copies of the buffers.

        ``completion_time_s`` is the time the mission completed (``None`` if it did not);
        ``occupancy`` gives the final map, kept when no closest approach was (no targets).
        """
        m = self._n
        best_occ = self._best_occ or _float32_grids(occupancy())
        return RunRecord(
            setup=self._setup,
            ping_time_s=self._t[:m].copy(),
            level_db=self._levels[:m].copy(),
            position_ned_m=self._pos[:m].copy(),
            euler_rad=self._eul[:m].copy(),
            velocity_body_mps=self._vel[:m].copy(),
            rates_body_rps=self._rates[:m].copy(),
            altitude_m=self._alt[:m].copy(),
            decisions=self._decisions,
            target_position_ned_m=self._tgt[:m].copy(),
            target_clearance_m=self._tclear[:m].copy(),
            seafloor_clearance_m=self._sclear[:m].copy(),
            waypoint_index=self._wp_index[:m].copy(),
            mission_completed=completion_time_s is not None,
            completion_time_s=completion_time_s,
            closest_approach_index=self._best_index,
            closest_approach_occupancy=best_occ,
            action_names=self._setup.avoider.decision.actions,
        )


def _float32_grids(occupancy: Mapping[str, FloatArray]) -> dict[str, FloatArray]:
    """The occupancy grids as float32 copies (what the run log stores)."""
    return {k: v.astype(np.float32) for k, v in occupancy.items()}


def _avoider(setup: RunSetup) -> Avoider | ThresholdAvoider:
    """The avoider the run flies: :class:`fewbeam.Avoider`, or the threshold baseline."""
    if setup.threshold is None:
        return Avoider(setup.geometry, setup.avoider)
    return ThresholdAvoider(setup.geometry, setup.threshold)


def run_closed_loop(
    setup: RunSetup, *, progress: Callable[[float], None] | None = None
) -> RunRecord:
    """Run one closed-loop encounter and record it.

    Each ping: sense (the sonar's ping and the navigation at the vehicle's state), step
    (the avoider, toward the guidance's waypoint), record (:class:`_Recorder`), act (the
    helm's set-points, the vehicle's dynamics over the ping interval).

    Parameters
    ----------
    setup
        The built scenario.
    progress
        Called with the fraction of ``duration_s`` done, about once a simulated second.

    Returns
    -------
    RunRecord
    """
    streams = np.random.SeedSequence(setup.seed).spawn(3)
    rng_sonar, rng_vehicle, rng_nav = (np.random.default_rng(s) for s in streams)
    geometry, world = setup.geometry, setup.world
    simulator = PingSimulator(
        geometry, setup.acoustics, world, cross_beam_fading=setup.cross_beam_fading
    )
    avoider = _avoider(setup)
    guidance = LOSGuidance.from_mission(setup.mission, lookahead_m=setup.lookahead_m)
    helm = setup.helm
    helm.reset()
    interval = geometry.ping_interval_s
    n_sub = max(1, round(interval / setup.dynamics_step_s))
    dt = interval / n_sub
    n_max = math.floor(setup.duration_s / interval + 1e-9) + 1
    use_model_background = setup.avoider.background == "model"
    recorder = _Recorder(setup, n_max)
    completion: float | None = None

    state = setup.initial_state
    last_progress = -1.0
    for n in range(n_max):
        t = n * interval
        if state.t_s != t:
            state = _with_time(state, t)
        # Sense: the ping the sonar records at the nose, the navigation with its errors.
        pose = _sonar_pose(state, setup.hull_length_m)
        ping = simulator.simulate_ping(pose, t, rng_sonar)
        altitude = world.altitude_m(state.position_ned_m)
        nav = _navigation(state, altitude, setup.navigation_noise, rng_nav)
        # Step: the helm's plan (the guidance's line and the vehicle's offset from it, a⁰).
        track = guidance.update(state.position_ned_m)
        waypoint = avoider_waypoint(guidance, track, state.position_ned_m)
        background = simulator.background_db(pose, t) if use_model_background else None
        decision = avoider.step(ping, nav, waypoint, background_db=background)
        # Record: the state the ping was sent from, what came back, what was decided.
        recorder.record(
            t, state, ping, altitude, decision, guidance.active_index, avoider.occupancy
        )
        if progress is not None and t - last_progress >= 1.0:
            progress(min(1.0, t / setup.duration_s))
            last_progress = t
        if guidance.finished:
            completion = t
            break
        # Act: the guidance's set-points for this state (its update above), through the helm.
        mission_sp = Setpoints(
            heading_rad=track.heading_rad, depth_m=track.depth_m, speed_mps=guidance.speed_mps
        )
        sp = helm.setpoints(
            mission_sp, state, decision.action, decision.takeover, altitude_m=altitude
        )
        for _ in range(n_sub):
            state = setup.vehicle.step(state, sp, dt, rng_vehicle)
    if progress is not None:
        progress(1.0)
    return recorder.finish(completion, avoider.occupancy)


def _with_time(state: VehicleState, t_s: float) -> VehicleState:
    """The same state stamped with the ping time (removes float drift of summed steps)."""
    return VehicleState(
        t_s=t_s,
        position_ned_m=state.position_ned_m,
        euler_rad=state.euler_rad,
        velocity_body_mps=state.velocity_body_mps,
        rates_body_rps=state.rates_body_rps,
    )
