"""The ROS 2 transport of ``fewbeam live``, public (needs the ``live`` extra: cyclonedds).

What a program in the same process needs to talk to the live loop over DDS as a ROS 2
node would: the sonar source and the sink, the DDS helpers (a leased domain
participant, ROS 2 topic names and QoS) and the message types they exchange. Imported
on its own, so that ``import fewbeam.live`` works without cyclonedds. Used by
``fewbeam bench``'s ROS 2 latency cases.
"""

from fewbeam.live._ros2 import Ros2Sink, Ros2SonarSource
from fewbeam.live._ros2_dds import DomainLease, dds_topic_name, reader_qos, writer_qos
from fewbeam.live._ros2_types import (
    AvoidanceDecision,
    Header,
    PingInfo,
    ProjectedSonarImage,
    SonarImageData,
    Time,
    Vector3,
)

__all__ = [
    "AvoidanceDecision",
    "DomainLease",
    "Header",
    "PingInfo",
    "ProjectedSonarImage",
    "Ros2Sink",
    "Ros2SonarSource",
    "SonarImageData",
    "Time",
    "Vector3",
    "dds_topic_name",
    "reader_qos",
    "writer_qos",
]
