"""From a validated :class:`Scenario` to the objects of the other modules (private module).

Degrees become radians here and nowhere else. Every library error raised while building a
part (a value the config models let through but the physics rejects) becomes a
:class:`~fewbeam.errors.ConfigError` naming the scenario's file and the table it came from.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from fewbeam.avoider import AvoiderConfig
from fewbeam.decision import TrajectoryModel
from fewbeam.errors import ConfigError, FewbeamError
from fewbeam.scenario._config import (
    AvoiderSection,
    BoxTarget,
    CrossLayout,
    CylinderTarget,
    HelmConfig,
    HorizontalFanLayout,
    KinematicVehicleConfig,
    LawnmowerMission,
    Paper9BeamLayout,
    Scenario,
    SingleBeamLayout,
    SphereTarget,
    TargetConfig,
    TetheredFloatTarget,
    TrajectoriesConfig,
    UniformFanLayout,
    VehicleConfig,
    WallTarget,
    WaypointsMission,
    setting_keys,
)
from fewbeam.scenario._config_load import scenario_source, scenario_to_dict
from fewbeam.scenario._runner import NavigationNoise, RunSetup
from fewbeam.settings import rekey
from fewbeam.simulate import SonarAcoustics
from fewbeam.sonar import SonarGeometry
from fewbeam.threshold import ThresholdConfig
from fewbeam.vehicle import (
    AvoidanceHelm,
    KinematicParams,
    KinematicVehicle,
    Mission,
    Remus100Params,
    Remus100Vehicle,
    Vehicle,
    VehicleState,
    lawnmower,
    trajectory_model_from_vehicle,
)
from fewbeam.world import (
    Boat,
    Box,
    Cylinder,
    Seafloor,
    Sphere,
    Surface,
    Target,
    TetheredFloat,
    Water,
    World,
)

__all__ = [
    "WORLD_STREAM",
    "AvoiderTables",
    "build_acoustics",
    "build_avoider_config",
    "build_geometry",
    "build_helm",
    "build_initial_state",
    "build_mission",
    "build_navigation_noise",
    "build_run_setup",
    "build_threshold_config",
    "build_trajectory_model",
    "build_vehicle",
    "build_world",
]

#: Spawn key of the world's random stream under the scenario seed: the runner spawns its
#: own streams (sonar, vehicle, navigation) as children 0..2 of ``SeedSequence(seed)``;
#: the world (float drift) is child 3.
WORLD_STREAM = 3


@contextmanager
def _part(sc: Scenario | str, key: str) -> Iterator[None]:
    """Turn a library error raised while building ``key`` into a ConfigError naming the file.

    ``sc`` is the scenario, or the name of the file the tables came from.
    """
    source = sc if isinstance(sc, str) else scenario_source(sc)
    try:
        yield
    except ConfigError as exc:
        if exc.source:  # already names its origin
            raise
        inner = f"{exc.key}: " if exc.key and exc.key not in str(exc) else ""
        raise ConfigError(f"{inner}{exc}", source=source, key=key) from None
    except FewbeamError as exc:
        raise ConfigError(str(exc), source=source, key=key) from None


@dataclasses.dataclass(frozen=True)
class AvoiderTables:
    """The tables an avoider is built from: a scenario's, or a ``fewbeam live`` file's.

    Parameters
    ----------
    avoider, vehicle, helm
        The ``[avoider]``, ``[vehicle]`` and ``[helm]`` tables.
    speed_mps
        The cruise speed the trajectories are derived at (the mission's).
    seed
        Seed of the decision's trajectory samples.
    ping_interval_s, dynamics_step_s
        The control interval and the dynamics step of the derivation.
    source
        The file the tables came from, for messages.
    """

    avoider: AvoiderSection
    vehicle: VehicleConfig
    helm: HelmConfig
    speed_mps: float
    seed: int
    ping_interval_s: float
    dynamics_step_s: float
    source: str

    @classmethod
    def of(cls, sc: Scenario) -> AvoiderTables:
        """A scenario's tables."""
        s = sc.scenario
        return cls(
            sc.avoider,
            sc.vehicle,
            sc.helm,
            sc.mission.speed_mps,
            s.seed,
            s.ping_interval_s,
            s.dynamics_step_s,
            scenario_source(sc),
        )


def _origin(sc: Scenario | AvoiderTables) -> Scenario | str:
    return sc.source if isinstance(sc, AvoiderTables) else sc


def _rad(deg: float) -> float:
    return math.radians(deg)


# ----------------------------------------------------------------------------- sonar
def build_geometry(sc: Scenario) -> SonarGeometry:
    """The sonar's beams and bins, with the scenario's ping interval.

    Examples
    --------
    >>> from fewbeam.scenario._config_load import load_scenario
    >>> g = build_geometry(load_scenario("claytor"))
    >>> g.n_beams, g.n_bins, g.ping_interval_s
    (9, 219, 0.1)
    """
    s = sc.sonar
    n_bins, max_range_m, interval_s = s.n_bins, s.max_range_m, sc.scenario.ping_interval_s
    with _part(sc, "sonar"):
        if isinstance(s, Paper9BeamLayout):
            return SonarGeometry.cross(
                5, n_bins=n_bins, max_range_m=max_range_m, ping_interval_s=interval_s
            )
        if isinstance(s, CrossLayout):
            return SonarGeometry.cross(
                s.n_per_fan,
                centre_width_deg=s.centre_width_deg,
                outer_width_deg=s.outer_width_deg,
                n_bins=n_bins,
                max_range_m=max_range_m,
                ping_interval_s=interval_s,
            )
        if isinstance(s, HorizontalFanLayout):
            return SonarGeometry.horizontal_fan(
                s.n_beams,
                centre_width_deg=s.centre_width_deg,
                outer_width_deg=s.outer_width_deg,
                n_bins=n_bins,
                max_range_m=max_range_m,
                ping_interval_s=interval_s,
            )
        if isinstance(s, SingleBeamLayout):
            return SonarGeometry.single_beam(
                s.width_deg, n_bins=n_bins, max_range_m=max_range_m, ping_interval_s=interval_s
            )
        assert isinstance(s, UniformFanLayout)
        return SonarGeometry.uniform_fan(
            s.n_beams,
            span_deg=s.span_deg,
            elevation_width_deg=s.elevation_width_deg,
            n_bins=n_bins,
            max_range_m=max_range_m,
            ping_interval_s=interval_s,
        )


def build_acoustics(sc: Scenario) -> SonarAcoustics:
    """The sonar's acoustic parameters (``[sonar.acoustics]``)."""
    a = sc.sonar.acoustics
    with _part(sc, "sonar.acoustics"):
        return SonarAcoustics(
            frequency_hz=a.frequency_hz,
            source_level_db=a.source_level_db,
            pulse_length_s=a.pulse_length_s,
            bandwidth_hz=a.bandwidth_hz,
            self_noise_db_per_hz=a.self_noise_db_per_hz,
        )


# ----------------------------------------------------------------------------- world
def _target(t: TargetConfig, rng: np.random.Generator) -> Target:
    if isinstance(t, SphereTarget):
        return Sphere(np.array(t.centre_ned_m), t.radius_m, t.ts_db)
    if isinstance(t, CylinderTarget):
        return Cylinder(
            np.array(t.centre_ned_m),
            np.array(t.axis_ned),
            t.length_m,
            t.radius_m,
            t.ts_broadside_db,
            diffuse_mu_db=t.diffuse_mu_db,
        )
    if isinstance(t, BoxTarget):
        return Box(
            np.array(t.centre_ned_m),
            0.5 * np.array(t.size_m),
            yaw_rad=_rad(t.yaw_deg),
            diffuse_mu_db=t.diffuse_mu_db,
            ts_db=t.ts_db,
        )
    if isinstance(t, WallTarget):
        return Box.wall(
            t.start_ne_m,
            t.end_ne_m,
            top_depth_m=t.top_depth_m,
            bottom_depth_m=t.bottom_depth_m,
            thickness_m=t.thickness_m,
            diffuse_mu_db=t.diffuse_mu_db,
        )
    assert isinstance(t, TetheredFloatTarget)
    drifting = TetheredFloat.drifting(
        t.anchor_ned_m,
        t.tether_m,
        rng,
        drift_amplitude_m=t.drift_amplitude_m,
        n_components=t.drift_components,
        min_period_s=t.drift_min_period_s,
        max_period_s=t.drift_max_period_s,
        ts_db=t.ts_db,
    )
    return dataclasses.replace(drifting, length_m=t.length_m, radius_m=t.radius_m)


def build_world(sc: Scenario, rng: np.random.Generator) -> World:
    """The lake with its targets and boats.

    Parameters
    ----------
    sc
        The scenario.
    rng
        Generator for the world's random parts (the drift of tethered floats), drawn in
        target order.

    Examples
    --------
    >>> from fewbeam.scenario._config_load import load_scenario
    >>> w = build_world(load_scenario("claytor"), np.random.default_rng(0))
    >>> len(w.targets), len(w.boats), w.seafloor.depth_m
    (1, 2, 27.0)
    """
    w = sc.water
    with _part(sc, "water"):
        profile = (
            tuple(zip(w.profile_depth_m, w.profile_temperature_c, strict=True))
            if w.profile_depth_m
            else None
        )
        water = Water(
            temperature_c=w.temperature_c,
            salinity_ppt=w.salinity_ppt,
            ph=w.ph,
            temperature_profile=profile,
            volume_scattering_db=w.volume_scattering_db,
        )
    with _part(sc, "lake"):
        seafloor = Seafloor(
            sc.lake.bottom_depth_m,
            slope_north=sc.lake.slope_north,
            slope_east=sc.lake.slope_east,
            lambert_mu_db=sc.lake.lambert_mu_db,
        )
    with _part(sc, "surface"):
        surface = Surface(sc.surface.wind_speed_mps)
    targets: list[Target] = []
    for i, t in enumerate(sc.targets):
        with _part(sc, f"targets[{i}]"):
            targets.append(_target(t, rng))
    boats: list[Boat] = []
    for i, b in enumerate(sc.boats):
        with _part(sc, f"boats[{i}]"):
            boats.append(
                Boat(
                    np.array(b.waypoints_ne_m),
                    speed_mps=b.speed_mps,
                    start_time_s=b.start_time_s,
                    source_level_1khz_db=b.source_level_1khz_db,
                    spectral_slope_db_per_decade=b.spectral_slope_db_per_decade,
                    depth_m=b.depth_m,
                )
            )
    with _part(sc, "scenario"):
        return World(water, seafloor, surface, tuple(targets), tuple(boats))


# ----------------------------------------------------------------- vehicle, mission
def build_vehicle(sc: Scenario | AvoiderTables) -> Vehicle:
    """The vehicle's dynamics: :class:`KinematicVehicle` or :class:`Remus100Vehicle`."""
    v = sc.vehicle
    with _part(_origin(sc), "vehicle"):
        if isinstance(v, KinematicVehicleConfig):
            return KinematicVehicle(
                KinematicParams(
                    heading_gain_per_s=v.heading_gain_per_s,
                    tau_yaw_s=v.tau_yaw_s,
                    max_yaw_rate_rps=_rad(v.max_yaw_rate_deg_s),
                    depth_gain_rad_per_m=_rad(v.depth_gain_deg_per_m),
                    max_pitch_rad=_rad(v.max_pitch_deg),
                    tau_pitch_s=v.tau_pitch_s,
                    tau_speed_s=v.tau_speed_s,
                    max_speed_mps=v.max_speed_mps,
                    min_control_speed_mps=v.min_control_speed_mps,
                    yaw_rate_noise_rps=_rad(v.yaw_rate_noise_deg_s),
                    pitch_noise_rad=_rad(v.pitch_noise_deg),
                    speed_noise_mps=v.speed_noise_mps,
                    max_substep_s=v.max_substep_s,
                )
            )
        return Remus100Vehicle(
            Remus100Params(length_m=v.hull_length_m, diameter_m=2.0 * v.hull_radius_m)
        )


def build_initial_state(sc: Scenario) -> VehicleState:
    """Where the vehicle starts: position, heading and speed, at rest in rotation."""
    v = sc.vehicle
    with _part(sc, "vehicle"):
        return VehicleState.initial(
            [v.start_ne_m[0], v.start_ne_m[1], v.depth_m], _rad(v.heading_deg), v.speed_mps
        )


def build_mission(sc: Scenario) -> Mission:
    """The waypoint mission (a lawnmower's waypoints or the explicit list).

    Examples
    --------
    >>> from fewbeam.scenario._config_load import load_scenario
    >>> build_mission(load_scenario("claytor")).waypoints.shape
    (6, 3)
    """
    m = sc.mission
    with _part(sc, "mission"):
        if isinstance(m, LawnmowerMission):
            points = lawnmower(
                [m.origin_ne_m[0], m.origin_ne_m[1], m.depth_m],
                _rad(m.heading_deg),
                m.leg_length_m,
                m.leg_spacing_m,
                m.n_legs,
                m.depth_m,
                m.first_turn,
            )
        else:
            assert isinstance(m, WaypointsMission)
            points = np.array(m.waypoints_ned_m, dtype=np.float64)
        return Mission(points, m.speed_mps, m.acceptance_radius_m)


def build_helm(sc: Scenario | AvoiderTables) -> AvoidanceHelm:
    """How avoidance actions become set-points (``[helm]``)."""
    h = sc.helm
    with _part(_origin(sc), "helm"):
        return AvoidanceHelm(
            heading_offset_rad=_rad(h.heading_offset_deg),
            depth_offset_m=h.depth_offset_m,
            min_depth_m=h.min_depth_m,
            min_altitude_m=h.min_altitude_m,
            max_depth_m=math.inf if h.max_depth_m is None else h.max_depth_m,
        )


def build_navigation_noise(sc: Scenario) -> NavigationNoise:
    """The errors of the navigation the avoider receives (``[navigation]``)."""
    n = sc.navigation
    return NavigationNoise(
        speed_std_mps=n.speed_std_mps,
        rate_std_rps=_rad(n.rate_std_deg_s),
        heading_std_rad=_rad(n.heading_std_deg),
        depth_std_m=n.depth_std_m,
    )


# --------------------------------------------------------------------------- avoider
#: Seed of the derivation's process-noise repeats: the derived model is a property of the
#: vehicle and speed, the same in every run (whatever its seed), so it is cached across runs.
TRAJECTORY_FIT_SEED = 0


def build_trajectory_model(sc: Scenario | AvoiderTables) -> TrajectoryModel:
    """The decision's trajectory model (``[avoider.trajectories]``).

    ``source = "vehicle"``: derived from the scenario's vehicle and helm at the mission
    speed over the avoider's horizon (:func:`fewbeam.vehicle.trajectory_model_from_vehicle`,
    cached), with the keys given replacing derived values; ``"manual"``: the keys given,
    the :class:`TrajectoryModel` defaults for the rest.

    Examples
    --------
    >>> from fewbeam.scenario._config_load import load_scenario
    >>> m = build_trajectory_model(load_scenario("head_on_sphere"))
    >>> round(math.degrees(m.turn_rate_rps), 2)
    5.95
    """
    t = sc if isinstance(sc, AvoiderTables) else AvoiderTables.of(sc)
    tr = t.avoider.trajectories
    given: dict[str, float] = {}
    for key, (name, degrees) in setting_keys(TrajectoriesConfig).items():
        value = getattr(tr, key)
        if value is not None:
            given[name] = _rad(value) if degrees else float(value)
    if tr.source == "manual":
        with _part(t.source, "avoider.trajectories"):
            return TrajectoryModel(**given)
    vehicle, helm = build_vehicle(t), build_helm(t)
    with _part(t.source, "avoider.trajectories"):
        derived = trajectory_model_from_vehicle(
            vehicle,
            t.speed_mps,
            helm,
            rng=np.random.default_rng(TRAJECTORY_FIT_SEED),
            horizon_s=t.avoider.horizon_s,
            dynamics_step_s=t.dynamics_step_s,
            control_interval_s=t.ping_interval_s,
        )
        return dataclasses.replace(derived, **given)


def build_avoider_config(sc: Scenario | AvoiderTables) -> AvoiderConfig:
    """The avoider's settings: measurement, motion and decision parts and its own fields.

    Each ``[avoider]`` key sets the field it names (:func:`setting_keys`), the others keep
    their defaults. ``avoider.vehicle_radius_m`` defaults to ``vehicle.hull_radius_m``; the
    decision's largest speed is the vehicle's (``vehicle.max_speed_mps`` for the kinematic
    model, else the avoider's default), its trajectories those of
    :func:`build_trajectory_model` seeded with the scenario's seed, and the nominal speed
    the mission's.

    Examples
    --------
    >>> from fewbeam.scenario._config_load import load_scenario
    >>> cfg = build_avoider_config(load_scenario("claytor"))
    >>> cfg.representation, cfg.measurement.sensitivity_db, cfg.decision.vehicle_radius_m
    ('2x2d', 10.0, 0.15)
    """
    t = sc if isinstance(sc, AvoiderTables) else AvoiderTables.of(sc)
    keys = setting_keys(AvoiderSection)
    changes = {name: getattr(t.avoider, key) for key, (name, _) in keys.items()}
    if changes["decision.vehicle_radius_m"] is None:
        changes["decision.vehicle_radius_m"] = t.vehicle.hull_radius_m
    if isinstance(t.vehicle, KinematicVehicleConfig):
        changes["decision.max_speed_mps"] = t.vehicle.max_speed_mps
    changes["decision.trajectory_model"] = build_trajectory_model(t)
    changes["decision.trajectory_seed"] = t.seed
    changes["nominal_speed_mps"] = t.speed_mps
    with _part(t.source, "avoider"):
        try:
            return AvoiderConfig().replace(**changes)
        except ConfigError as exc:  # name the file's key, not the field it sets
            key = {name: key for key, (name, _) in keys.items()}.get(exc.key or "", exc.key)
            raise rekey(exc, key) from None


def build_threshold_config(sc: Scenario) -> ThresholdConfig | None:
    """The threshold avoider's settings when ``avoider.kind = "threshold"``, else ``None``.

    ``[avoider.threshold]`` gives R, T and N (:class:`fewbeam.threshold.ThresholdConfig`);
    the actions are the avoider's ``actions``.

    Examples
    --------
    >>> from fewbeam.scenario._config_load import load_scenario
    >>> sc = load_scenario("head_on_sphere", overrides={"avoider.kind": "threshold"})
    >>> build_threshold_config(sc).range_m
    20.0
    """
    a = sc.avoider
    if a.kind != "threshold":
        return None
    t = a.threshold
    with _part(sc, "avoider.threshold"):
        return ThresholdConfig(
            range_m=t.range_m,
            threshold_db=t.threshold_db,
            clear_pings=t.clear_pings,
            actions=tuple(a.actions),
        )


# ------------------------------------------------------------------------ everything
def build_run_setup(sc: Scenario) -> RunSetup:
    """Everything the closed-loop runner needs, built from the scenario.

    The world's random parts come from child ``WORLD_STREAM`` of
    ``numpy.random.SeedSequence(scenario.seed)``, independent of the runner's streams.

    Examples
    --------
    >>> from fewbeam.scenario._config_load import load_scenario
    >>> setup = build_run_setup(load_scenario("head_on_sphere"))
    >>> setup.name, setup.duration_s, setup.geometry.n_beams
    ('head_on_sphere', 120.0, 9)
    """
    s = sc.scenario
    world_rng = np.random.default_rng(np.random.SeedSequence(s.seed, spawn_key=(WORLD_STREAM,)))
    with _part(sc, "scenario"):
        return RunSetup(
            name=s.name,
            seed=s.seed,
            geometry=build_geometry(sc),
            acoustics=build_acoustics(sc),
            cross_beam_fading=sc.sonar.cross_beam_fading,
            world=build_world(sc, world_rng),
            vehicle=build_vehicle(sc),
            initial_state=build_initial_state(sc),
            mission=build_mission(sc),
            avoider=build_avoider_config(sc),
            threshold=build_threshold_config(sc),
            duration_s=s.duration_s,
            dynamics_step_s=s.dynamics_step_s,
            hull_radius_m=sc.vehicle.hull_radius_m,
            hull_length_m=sc.vehicle.hull_length_m,
            lookahead_m=sc.mission.lookahead_m,
            helm=build_helm(sc),
            navigation_noise=build_navigation_noise(sc),
            corridor_half_width_m=sc.metrics.corridor_half_width_m,
            configuration_json=json.dumps(scenario_to_dict(sc), sort_keys=True),
        )
