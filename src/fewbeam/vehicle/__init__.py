"""Vehicle models, autopilots, guidance and missions (above the onboard core)."""

from fewbeam.vehicle._autopilot import Remus100Autopilot, Remus100AutopilotGains, Remus100Vehicle
from fewbeam.vehicle._guidance import GuidanceOutput, LOSGuidance, desired_pitch_to, heading_to
from fewbeam.vehicle._helm import ACTIONS, AvoidanceHelm
from fewbeam.vehicle._kinematic import KinematicParams, KinematicVehicle
from fewbeam.vehicle._mission import Mission, lawnmower
from fewbeam.vehicle._remus import Remus100, lamb_k_factors
from fewbeam.vehicle._remus_params import Remus100Controls, Remus100Params
from fewbeam.vehicle._state import Setpoints, Vehicle, VehicleState, wrap_angle_rad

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
    "Vehicle",
    "VehicleState",
    "desired_pitch_to",
    "heading_to",
    "lamb_k_factors",
    "lawnmower",
    "wrap_angle_rad",
]
