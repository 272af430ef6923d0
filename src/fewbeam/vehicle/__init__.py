"""Vehicle models, autopilots, guidance and missions (above the onboard core)."""

from fewbeam.vehicle._autopilot import Remus100Autopilot, Remus100AutopilotGains, Remus100Vehicle
from fewbeam.vehicle._guidance import (
    GuidanceOutput,
    LOSGuidance,
    avoider_waypoint,
    desired_pitch_to,
    heading_to,
)
from fewbeam.vehicle._helm import ACTIONS, AvoidanceHelm
from fewbeam.vehicle._kinematic import KinematicParams, KinematicVehicle
from fewbeam.vehicle._mission import Mission, lawnmower
from fewbeam.vehicle._remus import Remus100, lamb_k_factors
from fewbeam.vehicle._remus_params import Remus100Controls, Remus100Params
from fewbeam.vehicle._state import Setpoints, Vehicle, VehicleState, wrap_angle_rad
from fewbeam.vehicle._step_response import StepResponse, vehicle_step_response
from fewbeam.vehicle._trajectory_fit import trajectory_model_from_vehicle
from fewbeam.vehicle._trajectory_record import TrajectoryFit, fit_held_manoeuvres

__all__ = [
    "ACTIONS",
    "AvoidanceHelm",
    "GuidanceOutput",
    "KinematicParams",
    "KinematicVehicle",
    "LOSGuidance",
    "Mission",
    "Remus100",
    "Remus100Autopilot",
    "Remus100AutopilotGains",
    "Remus100Controls",
    "Remus100Params",
    "Remus100Vehicle",
    "Setpoints",
    "StepResponse",
    "TrajectoryFit",
    "Vehicle",
    "VehicleState",
    "avoider_waypoint",
    "desired_pitch_to",
    "fit_held_manoeuvres",
    "heading_to",
    "lamb_k_factors",
    "lawnmower",
    "trajectory_model_from_vehicle",
    "vehicle_step_response",
    "wrap_angle_rad",
]
