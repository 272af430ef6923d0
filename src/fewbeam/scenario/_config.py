"""The scenario file's tree as validated, frozen pydantic models (private module).

A scenario is a TOML file; its tables map one to one onto the models below, which reject
unknown keys (``extra="forbid"``), check types strictly (a number is never a string, a
count never a float) and check ranges. Angles are degrees at this boundary only, in keys
ending in ``_deg`` (or ``_deg_s`` for rates); the ``build_*`` functions convert them to
radians. Every key, unit, default and range is documented in ``docs/scenario-format.md``.

Defaults equal those of the classes the scenario is built into (``tests/scenario`` checks
that they agree); the ``[avoider]`` keys take theirs from :class:`~fewbeam.AvoiderConfig`
itself.
"""

from __future__ import annotations

import itertools
import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, Field, field_validator, model_validator

from fewbeam.avoider import AvoiderConfig, BackgroundSource, Representation
from fewbeam.config import ConfigTable
from fewbeam.measurement import Attribution, Family
from fewbeam.motion import CombineRule

__all__ = [
    "AcousticsConfig",
    "AvoiderSection",
    "BoatConfig",
    "BoxTarget",
    "CrossLayout",
    "CylinderTarget",
    "HelmConfig",
    "HorizontalFanLayout",
    "KinematicVehicleConfig",
    "LakeConfig",
    "LawnmowerMission",
    "MetricsConfig",
    "MissionConfig",
    "NavigationConfig",
    "Paper9BeamLayout",
    "Remus100VehicleConfig",
    "Scenario",
    "ScenarioSection",
    "SingleBeamLayout",
    "SonarConfig",
    "SphereTarget",
    "SurfaceConfig",
    "TargetConfig",
    "TetheredFloatTarget",
    "ThresholdSection",
    "TrajectoriesConfig",
    "UniformFanLayout",
    "VehicleConfig",
    "WallTarget",
    "WaterConfig",
    "WaypointsMission",
    "setting_keys",
]


_Table = ConfigTable


Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
Probability = Annotated[float, Field(gt=0.0, lt=1.0)]
Fraction = Annotated[float, Field(ge=0.0, le=1.0)]
Level = Annotated[float, Field(ge=-300.0, le=300.0, allow_inf_nan=False)]
Vec2 = tuple[Finite, Finite]
Vec3 = tuple[Finite, Finite, Finite]
Width = Annotated[float, Field(gt=0.0, lt=180.0)]
Count = Annotated[int, Field(ge=1)]


def _odd(value: int) -> int:
    if value % 2 == 0:
        raise ValueError(f"expected an odd number (got {value})")
    return value


# ------------------------------------------------------------------------ [scenario]
class ScenarioSection(_Table):
    """``[scenario]``: name, seed, duration and time steps."""

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$", max_length=64)]
    description: str = ""
    seed: Annotated[int, Field(ge=0, lt=2**63)] = 0
    duration_s: Annotated[float, Field(gt=0.0, le=86400.0)]
    ping_interval_s: Annotated[float, Field(gt=0.0, le=10.0)] = 0.1
    dynamics_step_s: Annotated[float, Field(gt=0.0, le=10.0)] = 0.02


# ---------------------------------------------------------------- world: water, lake
class WaterConfig(_Table):
    """``[water]``: temperature, salinity, pH, profile, volume scattering."""

    temperature_c: Annotated[float, Field(ge=-2.0, le=40.0)] = 20.0
    salinity_ppt: Annotated[float, Field(ge=0.0, le=45.0)] = 0.1
    ph: Annotated[float, Field(gt=0.0, lt=14.0)] = 7.5
    profile_depth_m: tuple[NonNegative, ...] = ()
    profile_temperature_c: tuple[Annotated[float, Field(ge=-2.0, le=40.0)], ...] = ()
    volume_scattering_db: Annotated[float, Field(ge=-150.0, le=0.0)] = -80.0

    @model_validator(mode="after")
    def _profile(self) -> WaterConfig:
        d, t = self.profile_depth_m, self.profile_temperature_c
        if len(d) != len(t):
            raise ValueError(
                f"profile_temperature_c: expected as many items as profile_depth_m, {len(d)} "
                f"(got {len(t)})"
            )
        if any(b <= a for a, b in itertools.pairwise(d)):
            raise ValueError(
                f"profile_depth_m: expected strictly increasing depths (got {list(d)})"
            )
        return self


class LakeConfig(_Table):
    """``[lake]``: the bottom (depth at the origin, planar slope, scattering)."""

    bottom_depth_m: Annotated[float, Field(gt=0.0, le=11000.0)] = 27.0
    slope_north: Annotated[float, Field(ge=-1.0, le=1.0)] = 0.0
    slope_east: Annotated[float, Field(ge=-1.0, le=1.0)] = 0.0
    lambert_mu_db: Annotated[float, Field(ge=-60.0, le=0.0)] = -27.0


class SurfaceConfig(_Table):
    """``[surface]``: wind speed at 10 m height."""

    wind_speed_mps: Annotated[float, Field(ge=0.0, le=50.0)] = 3.0


# --------------------------------------------------------------------- [[targets]]
class SphereTarget(_Table):
    """``kind = "sphere"``."""

    kind: Literal["sphere"]
    centre_ned_m: Vec3
    radius_m: Positive
    ts_db: Level | None = None


class CylinderTarget(_Table):
    """``kind = "cylinder"``: a finite cylinder, axis in NED (normalised when built)."""

    kind: Literal["cylinder"]
    centre_ned_m: Vec3
    axis_ned: Vec3 = (0.0, 0.0, 1.0)
    length_m: Positive
    radius_m: Positive
    ts_broadside_db: Level | None = None
    diffuse_mu_db: Annotated[float, Field(ge=-60.0, le=0.0)] = -27.0

    @field_validator("axis_ned")
    @classmethod
    def _nonzero(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if math.hypot(*v) == 0.0:
            raise ValueError("expected a non-zero direction")
        return v


class BoxTarget(_Table):
    """``kind = "box"``: a rectangular box turned by ``yaw_deg`` about the vertical."""

    kind: Literal["box"]
    centre_ned_m: Vec3
    size_m: tuple[Positive, Positive, Positive]
    yaw_deg: Finite = 0.0
    diffuse_mu_db: Annotated[float, Field(ge=-60.0, le=0.0)] = -27.0
    ts_db: Level | None = None


class WallTarget(_Table):
    """``kind = "wall"``: a thin vertical box from ``start_ne_m`` to ``end_ne_m``."""

    kind: Literal["wall"]
    start_ne_m: Vec2
    end_ne_m: Vec2
    top_depth_m: NonNegative
    bottom_depth_m: Positive
    thickness_m: Positive = 0.2
    diffuse_mu_db: Annotated[float, Field(ge=-60.0, le=0.0)] = -27.0

    @model_validator(mode="after")
    def _shape(self) -> WallTarget:
        if self.start_ne_m == self.end_ne_m:
            raise ValueError(
                f"end_ne_m: expected a point other than start_ne_m (got {list(self.end_ne_m)})"
            )
        if self.bottom_depth_m <= self.top_depth_m:
            raise ValueError(
                f"bottom_depth_m: expected a depth below top_depth_m = {self.top_depth_m:g} m "
                f"(got {self.bottom_depth_m:g})"
            )
        return self


class TetheredFloatTarget(_Table):
    """``kind = "tethered_float"``: a float on a taut rope from an anchor, drifting."""

    kind: Literal["tethered_float"]
    anchor_ned_m: Vec3
    tether_m: Positive
    length_m: Positive = 1.5
    radius_m: Positive = 0.035
    ts_db: Level = -27.0
    drift_amplitude_m: NonNegative = 0.4
    drift_components: Annotated[int, Field(ge=1, le=32)] = 3
    drift_min_period_s: Positive = 20.0
    drift_max_period_s: Positive = 120.0

    @model_validator(mode="after")
    def _drift(self) -> TetheredFloatTarget:
        if self.drift_max_period_s < self.drift_min_period_s:
            raise ValueError(
                f"drift_max_period_s: expected >= drift_min_period_s = "
                f"{self.drift_min_period_s:g} s (got {self.drift_max_period_s:g})"
            )
        if self.drift_amplitude_m >= 0.5 * self.tether_m:
            raise ValueError(
                f"drift_amplitude_m: expected less than half the tether, "
                f"{0.5 * self.tether_m:g} m (got {self.drift_amplitude_m:g})"
            )
        if self.tether_m >= self.anchor_ned_m[2]:
            raise ValueError(
                f"tether_m: expected less than the anchor's depth, {self.anchor_ned_m[2]:g} m, "
                f"or the float breaks the surface (got {self.tether_m:g})"
            )
        return self


TargetConfig = Annotated[
    SphereTarget | CylinderTarget | BoxTarget | WallTarget | TetheredFloatTarget,
    Field(discriminator="kind"),
]


# ------------------------------------------------------------------------ [[boats]]
class BoatConfig(_Table):
    """``[[boats]]``: a boat on straight legs at constant speed, a broadband noise source."""

    waypoints_ne_m: Annotated[tuple[Vec2, ...], Field(min_length=2)]
    speed_mps: Annotated[float, Field(gt=0.0, le=50.0)] = 8.0
    start_time_s: Finite = 0.0
    source_level_1khz_db: Annotated[float, Field(ge=80.0, le=220.0)] = 140.0
    spectral_slope_db_per_decade: Annotated[float, Field(ge=-60.0, le=0.0)] = -20.0
    depth_m: Annotated[float, Field(gt=0.0, le=20.0)] = 0.5


# ------------------------------------------------------------------------- [vehicle]
class _VehicleBase(_Table):
    start_ne_m: Vec2 = (0.0, 0.0)
    depth_m: Positive = 10.0
    heading_deg: Finite = 0.0
    speed_mps: Annotated[float, Field(ge=0.0, le=10.0)] = 1.5


class KinematicVehicleConfig(_VehicleBase):
    """``model = "kinematic"``: first-order yaw-rate, pitch and speed responses."""

    model: Literal["kinematic"]
    hull_radius_m: Positive = 0.15
    hull_length_m: Positive = 2.0
    heading_gain_per_s: Positive = 0.2
    tau_yaw_s: Positive = 1.0
    max_yaw_rate_deg_s: Annotated[float, Field(gt=0.0, le=180.0)] = math.degrees(0.15)
    depth_gain_deg_per_m: Positive = math.degrees(0.1)
    max_pitch_deg: Annotated[float, Field(gt=0.0, lt=90.0)] = 20.0
    tau_pitch_s: Positive = 1.0
    tau_speed_s: Positive = 5.0
    max_speed_mps: Annotated[float, Field(gt=0.0, le=10.0)] = 2.5
    min_control_speed_mps: Positive = 0.5
    yaw_rate_noise_deg_s: NonNegative = 0.0
    pitch_noise_deg: NonNegative = 0.0
    speed_noise_mps: NonNegative = 0.0
    max_substep_s: Positive = 0.02


class Remus100VehicleConfig(_VehicleBase):
    """``model = "remus100"``: the 6-DOF REMUS 100-class model with its autopilots."""

    model: Literal["remus100"]
    hull_radius_m: Positive = 0.095
    hull_length_m: Positive = 1.6


VehicleConfig = Annotated[
    KinematicVehicleConfig | Remus100VehicleConfig, Field(discriminator="model")
]


class HelmConfig(_Table):
    """``[helm]``: how an avoidance action becomes autopilot set-points."""

    heading_offset_deg: Annotated[float, Field(gt=0.0, lt=180.0)] = 30.0
    depth_offset_m: Positive = 3.0
    min_depth_m: NonNegative = 1.0
    min_altitude_m: NonNegative = 3.0
    max_depth_m: Positive | None = None


# --------------------------------------------------------------------------- [sonar]
class AcousticsConfig(_Table):
    """``[sonar.acoustics]``: frequency, source level, pulse, bandwidth, self-noise."""

    frequency_hz: Annotated[float, Field(ge=1e3, le=5e6)] = 200e3
    source_level_db: Annotated[float, Field(ge=100.0, le=260.0)] = 200.0
    pulse_length_s: Annotated[float, Field(gt=0.0, le=1.0)] | None = None
    bandwidth_hz: Annotated[float, Field(gt=0.0, le=5e6)] | None = None
    self_noise_db_per_hz: Annotated[float, Field(ge=-50.0, le=150.0)] = 30.0


class _LayoutBase(_Table):
    n_bins: Annotated[int, Field(ge=1, le=100_000)] = 219
    max_range_m: Annotated[float, Field(gt=0.0, le=10_000.0)] = 50.0
    cross_beam_fading: Literal["correlated", "independent"] = "correlated"
    acoustics: AcousticsConfig = AcousticsConfig()


class Paper9BeamLayout(_LayoutBase):
    """``layout = "paper_9beam"``: the prototype's 5 + 5 cross."""

    layout: Literal["paper_9beam"]


class CrossLayout(_LayoutBase):
    """``layout = "cross"``: two fans of ``n_per_fan`` beams sharing the centre beam."""

    layout: Literal["cross"]
    n_per_fan: Annotated[int, Field(ge=1, le=99)] = 5
    centre_width_deg: Width = 10.0
    outer_width_deg: Width = 20.0

    @field_validator("n_per_fan")
    @classmethod
    def _odd_count(cls, v: int) -> int:
        return _odd(v)


class HorizontalFanLayout(_LayoutBase):
    """``layout = "horizontal_fan"``: the horizontal fan of a cross alone."""

    layout: Literal["horizontal_fan"]
    n_beams: Annotated[int, Field(ge=1, le=99)] = 5
    centre_width_deg: Width = 10.0
    outer_width_deg: Width = 20.0

    @field_validator("n_beams")
    @classmethod
    def _odd_count(cls, v: int) -> int:
        return _odd(v)


class SingleBeamLayout(_LayoutBase):
    """``layout = "single_beam"``: one forward beam."""

    layout: Literal["single_beam"]
    width_deg: Width = 10.0


class UniformFanLayout(_LayoutBase):
    """``layout = "uniform_fan"``: ``n_beams`` equal beams across ``span_deg``."""

    layout: Literal["uniform_fan"]
    n_bins: Annotated[int, Field(ge=1, le=100_000)] = 512
    n_beams: Annotated[int, Field(ge=1, le=1024)] = 128
    span_deg: Width = 90.0
    elevation_width_deg: Width = 20.0


SonarConfig = Annotated[
    Paper9BeamLayout | CrossLayout | HorizontalFanLayout | SingleBeamLayout | UniformFanLayout,
    Field(discriminator="layout"),
]


# ------------------------------------------------------------------------- [avoider]
_AVOIDER_DEFAULTS = AvoiderConfig()


def _setting(name: str, *, derived: bool = False) -> Any:
    """A key of ``[avoider]`` that sets the :class:`~fewbeam.AvoiderConfig` field ``name``.

    ``name`` is dotted into the parts (``"decision.c_d"``); the key's default is that
    field's default, or ``None`` when ``derived`` (the build derives the value from the
    other tables). The key's type and range, the file's own, are declared with it.
    """
    default: object = None
    if not derived:
        default = _AVOIDER_DEFAULTS
        for part in name.split("."):
            default = getattr(default, part)
    return Field(default=default, json_schema_extra={"sets": name, "degrees": False})


def _model_key(name: str, *, degrees: bool = False) -> Any:
    """A key of ``[avoider.trajectories]`` that sets the :class:`TrajectoryModel` field
    ``name``, in degrees where ``degrees`` (radians in the model); unset by default."""
    return Field(default=None, json_schema_extra={"sets": name, "degrees": degrees})


def setting_keys(model: type[BaseModel]) -> dict[str, tuple[str, bool]]:
    """The keys of a table that set fields of a library class: for each, the (dotted)
    field it sets and whether the key is in degrees (the field in radians).

    >>> setting_keys(AvoiderSection)["likelihood"]
    ('measurement.family', False)
    >>> setting_keys(TrajectoriesConfig)["turn_rate_deg_s"]
    ('turn_rate_rps', True)
    """
    out: dict[str, tuple[str, bool]] = {}
    for key, info in model.model_fields.items():
        extra = info.json_schema_extra
        if isinstance(extra, dict) and isinstance(extra.get("sets"), str):
            out[key] = (str(extra["sets"]), extra.get("degrees") is True)
    return out


class TrajectoriesConfig(_Table):
    """``[avoider.trajectories]``: the stochastic vehicle-response model of the decision.

    ``source = "vehicle"`` derives the model from the scenario's vehicle at the mission
    speed (:func:`fewbeam.vehicle.trajectory_model_from_vehicle`), and a key given here
    replaces the derived value; ``"manual"`` takes the keys given and the library
    defaults of :class:`fewbeam.decision.TrajectoryModel` for the rest.
    """

    source: Literal["vehicle", "manual"] = "vehicle"
    turn_rate_deg_s: Positive | None = _model_key("turn_rate_rps", degrees=True)
    turn_rate_std_deg_s: NonNegative | None = _model_key("turn_rate_std_rps", degrees=True)
    pitch_deg: Annotated[float, Field(gt=0.0, lt=60.0)] | None = _model_key(
        "pitch_rad", degrees=True
    )
    pitch_std_deg: NonNegative | None = _model_key("pitch_std_rad", degrees=True)
    hold_yaw_rate_std_deg_s: NonNegative | None = _model_key("hold_yaw_rate_std_rps", degrees=True)
    hold_pitch_std_deg: NonNegative | None = _model_key("hold_pitch_std_rad", degrees=True)
    yaw_tau_s: Positive | None = _model_key("yaw_tau_s")
    pitch_tau_s: Positive | None = _model_key("pitch_tau_s")
    speed_rel_std: Annotated[float, Field(ge=0.0, le=1.0)] | None = _model_key("speed_rel_std")
    min_turn_radius_m: Positive | None = _model_key("min_turn_radius_m")
    min_control_speed_mps: NonNegative | None = _model_key("min_control_speed_mps")
    full_control_speed_mps: Positive | None = _model_key("full_control_speed_mps")

    @model_validator(mode="after")
    def _speeds(self) -> TrajectoriesConfig:
        lo, hi = self.min_control_speed_mps, self.full_control_speed_mps
        if lo is not None and hi is not None and hi <= lo:
            raise ValueError(
                f"full_control_speed_mps: expected more than min_control_speed_mps = "
                f"{lo:g} m/s (got {hi:g})"
            )
        return self


class ThresholdSection(_Table):
    """``[avoider.threshold]``: the hand-written threshold avoider (``kind = "threshold"``)."""

    range_m: Positive = 20.0
    threshold_db: Annotated[float, Field(gt=0.0, le=60.0)] = 12.0
    clear_pings: Annotated[int, Field(ge=1, le=100_000)] = 20


Action = Literal["straight", "left", "right", "up", "down"]


class AvoiderSection(_Table):
    """``[avoider]``: the paper's parameters and the avoider's safeguards.

    Each key but ``kind``, ``trajectories`` and ``threshold`` sets one
    :class:`~fewbeam.AvoiderConfig` field, named with it (:func:`setting_keys`), and
    defaults to that field's default.
    """

    kind: Literal["fewbeam", "threshold"] = "fewbeam"
    representation: Representation = _setting("representation")
    background: BackgroundSource = _setting("background")
    likelihood: Family = _setting("measurement.family")
    sensitivity_db: Annotated[float, Field(ge=0.0, le=60.0)] = _setting(
        "measurement.sensitivity_db"
    )
    c_d: Fraction = _setting("decision.c_d")
    waypoint_cost_c: NonNegative = _setting("decision.waypoint_cost_c")
    collision_cost_c1: NonNegative = _setting("decision.collision_cost_c1")
    manoeuvre_cost_cm: NonNegative = _setting("decision.manoeuvre_cost_cm")
    risk_tolerance: Probability = _setting("decision.risk_tolerance")
    horizon_s: Annotated[float, Field(gt=0.0, le=600.0)] = _setting("decision.horizon_s")
    vehicle_radius_m: Positive | None = _setting("decision.vehicle_radius_m", derived=True)
    margin_m: NonNegative = _setting("decision.margin_m")
    n_trajectories: Annotated[int, Field(ge=1, le=1000)] = _setting("decision.n_trajectories")
    actions: tuple[Action, ...] = _setting("decision.actions")
    prior: Probability = _setting("prior")
    p_min: Probability = _setting("p_min")
    p_max: Probability = _setting("p_max")
    hold_min_decisions: Annotated[int, Field(ge=0)] = _setting("decision.hold_min_decisions")
    release_factor: Annotated[float, Field(gt=0.0, le=1.0)] = _setting("decision.release_factor")
    combine: CombineRule = _setting("motion.combine")
    boat_noise_rejection: bool = _setting("boat_noise_rejection")
    noise_rejection_db: Positive = _setting("noise_rejection_db")
    attribution: Attribution = _setting("measurement.attribution")
    a0: Literal["helm_plan", "hold_heading"] = _setting("decision.a0")
    commit_side: bool = _setting("decision.commit_side")
    horizon_min_m: NonNegative = _setting("decision.horizon_min_m")
    blanking_m: NonNegative = _setting("decision.blanking_m")
    saturation_probability: Annotated[float, Field(gt=0.0, le=1.0)] = _setting(
        "decision.saturation_probability"
    )
    trajectories: TrajectoriesConfig = TrajectoriesConfig()
    threshold: ThresholdSection = ThresholdSection()

    @model_validator(mode="after")
    def _checks(self) -> AvoiderSection:
        if "straight" not in self.actions:
            raise ValueError(
                f"actions: expected a list containing 'straight' (got {list(self.actions)})"
            )
        if len(set(self.actions)) != len(self.actions):
            raise ValueError(f"actions: expected no action twice (got {list(self.actions)})")
        if not self.p_min <= self.prior <= self.p_max:
            raise ValueError(
                f"prior: expected p_min <= prior <= p_max = [{self.p_min:g}, {self.p_max:g}] "
                f"(got {self.prior:g})"
            )
        return self


# ------------------------------------------------------------------------- [mission]
class _MissionBase(_Table):
    speed_mps: Annotated[float, Field(gt=0.0, le=10.0)] = 1.5
    acceptance_radius_m: Positive = 5.0
    lookahead_m: Positive = 10.0


class LawnmowerMission(_MissionBase):
    """``kind = "lawnmower"``: a boustrophedon survey."""

    kind: Literal["lawnmower"]
    origin_ne_m: Vec2 = (0.0, 0.0)
    heading_deg: Finite = 0.0
    leg_length_m: Positive
    leg_spacing_m: Positive
    n_legs: Annotated[int, Field(ge=1, le=1000)]
    depth_m: Positive
    first_turn: Literal["starboard", "port"] = "starboard"


class WaypointsMission(_MissionBase):
    """``kind = "waypoints"``: an explicit list of ``[north_m, east_m, depth_m]``."""

    kind: Literal["waypoints"]
    waypoints_ned_m: Annotated[tuple[Vec3, ...], Field(min_length=1)]


MissionConfig = Annotated[LawnmowerMission | WaypointsMission, Field(discriminator="kind")]


# ------------------------------------------------------------ [navigation], [metrics]
class NavigationConfig(_Table):
    """``[navigation]``: one-sigma errors of the navigation the avoider receives."""

    speed_std_mps: NonNegative = 0.05
    rate_std_deg_s: NonNegative = 0.5
    heading_std_deg: NonNegative = 1.0
    depth_std_m: NonNegative = 0.05


class MetricsConfig(_Table):
    """``[metrics]``: how a run is scored."""

    corridor_half_width_m: Positive = 10.0


# ------------------------------------------------------------------------ the whole file
class Scenario(_Table):
    """A whole scenario file. Build its objects with the ``build_*`` functions.

    Examples
    --------
    >>> sc = Scenario.model_validate({
    ...     "scenario": {"name": "tiny", "duration_s": 10.0},
    ...     "vehicle": {"model": "kinematic"},
    ...     "sonar": {"layout": "paper_9beam"},
    ...     "mission": {"kind": "waypoints", "waypoints_ned_m": [[50.0, 0.0, 10.0]]},
    ... })
    >>> sc.scenario.name, sc.sonar.n_bins, sc.avoider.sensitivity_db
    ('tiny', 219, 7.0)
    """

    scenario: ScenarioSection
    water: WaterConfig = WaterConfig()
    lake: LakeConfig = LakeConfig()
    surface: SurfaceConfig = SurfaceConfig()
    targets: tuple[TargetConfig, ...] = ()
    boats: tuple[BoatConfig, ...] = ()
    vehicle: VehicleConfig
    helm: HelmConfig = HelmConfig()
    sonar: SonarConfig
    avoider: AvoiderSection = AvoiderSection()
    mission: MissionConfig
    navigation: NavigationConfig = NavigationConfig()
    metrics: MetricsConfig = MetricsConfig()
