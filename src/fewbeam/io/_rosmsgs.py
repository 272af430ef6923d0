"""ROS 2 message definitions used by the bag export and import, as .msg text.

``marine_acoustic_msgs`` is the package of the marine_msgs repository (UW-APL and
partners, release 2.x for ROS 2); its definitions are written here from the published
field lists so that rosbags can (de)serialise them without a ROS installation.
``fewbeam_msgs/msg/AvoidanceDecision`` is fewbeam's own. The standard types
(``std_msgs``, ``geometry_msgs``, ``nav_msgs``) come from rosbags' ROS 2 Humble store.
"""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "CODE_DTYPES",
    "DECISION_MSG",
    "DECISION_TYPE",
    "DTYPE_CODES",
    "IMAGE_TYPE",
    "MSG_DEFINITIONS",
    "ODOM_TYPE",
    "image_samples",
    "typestore",
]

IMAGE_TYPE = "marine_acoustic_msgs/msg/ProjectedSonarImage"
ODOM_TYPE = "nav_msgs/msg/Odometry"
DECISION_TYPE = "fewbeam_msgs/msg/AvoidanceDecision"

PING_INFO_MSG = """\
# Center frequency of sonar in Hz
# Set to 0 if unavailable
float32 frequency

# Speed of sound (m/s) used to calculate ranges;
# Set to 0 if unavailable
float32 sound_speed

# Sonar reported beamwidths, in radians; may be empty if not reported
float32[] tx_beamwidths
float32[] rx_beamwidths
"""

#: SonarImageData dtype code (its ``DTYPE_*`` constants) -> numpy scalar type.
CODE_DTYPES: dict[int, type[np.generic]] = {
    0: np.uint8,
    1: np.int8,
    2: np.uint16,
    3: np.int16,
    4: np.uint32,
    5: np.int32,
    6: np.uint64,
    7: np.int64,
    8: np.float32,
    9: np.float64,
}


def image_samples(image: Any, n_beams: int, n_bins: int, layout: str) -> npt.NDArray[Any]:
    """A SonarImageData's samples as ``(n_beams, n_bins)``, in its dtype (native byte order).

    Parameters
    ----------
    image
        The message's ``image`` (``beam_count``, ``dtype``, ``is_bigendian``, ``data``).
    n_beams, n_bins
        The beam directions and ranges the message gives.
    layout
        ``"range-major"`` (all beams of a range, range after range) or ``"beam-major"``
        order of ``data``.

    Raises
    ------
    ValueError
        A ``beam_count`` that differs from ``n_beams``, an unknown dtype code, or data of
        the wrong length.
    """
    if int(image.beam_count) != n_beams:
        raise ValueError(
            f"image.beam_count {image.beam_count} differs from the {n_beams} beam directions"
        )
    if int(image.dtype) not in CODE_DTYPES:
        raise ValueError(f"unknown image dtype code {image.dtype} (expected 0-9)")
    dt = np.dtype(CODE_DTYPES[int(image.dtype)]).newbyteorder(">" if image.is_bigendian else "<")
    raw = bytes(image.data)
    if len(raw) != n_beams * n_bins * dt.itemsize:
        raise ValueError(
            f"image data has {len(raw)} bytes, expected {n_beams} beams x {n_bins} bins x "
            f"{dt.itemsize} bytes ({dt.name})"
        )
    flat = np.frombuffer(raw, dtype=dt).astype(dt.newbyteorder("="))
    if layout == "range-major":
        return flat.reshape(n_bins, n_beams).T
    return flat.reshape(n_beams, n_bins)


#: numpy dtype -> SonarImageData dtype code, the inverse of :data:`CODE_DTYPES`.
DTYPE_CODES: dict[np.dtype[Any], int] = {np.dtype(t): c for c, t in CODE_DTYPES.items()}

SONAR_IMAGE_DATA_MSG = """\
bool    is_bigendian

uint32  DTYPE_UINT8 = 0
uint32  DTYPE_INT8 = 1
uint32  DTYPE_UINT16 = 2
uint32  DTYPE_INT16 = 3
uint32  DTYPE_UINT32 = 4
uint32  DTYPE_INT32 = 5
uint32  DTYPE_UINT64 = 6
uint32  DTYPE_INT64 = 7
uint32  DTYPE_FLOAT32 = 8
uint32  DTYPE_FLOAT64 = 9

uint32  dtype

# the number of beams associated with the image
uint32 beam_count

# the pixel data
uint8[] data
"""

PROJECTED_SONAR_IMAGE_MSG = """\
# Single scan from an imaging sonar: Z forward in the plane of the fan, X up.
# The header time is the time the ping was transmitted.
std_msgs/Header header

PingInfo ping_info

geometry_msgs/Vector3[] beam_directions

# Center of each range bin in meters.
float32[] ranges

SonarImageData image
"""

DECISION_MSG = """\
# One decision of the fewbeam collision avoider (one per ping).
# header.stamp: time of the ping the decision answers; header.frame_id: the vehicle body frame.
std_msgs/Header header

# Commanded action (one of action_names), or empty when the avoider made no decision.
string action

# Action of least posterior expected loss (one of action_names, or empty).
string best_action

# True when the avoider has control; false when the helm / waypoint guidance drives.
bool takeover

# The actions scored, in the order of the two arrays below.
string[] action_names

# P(collision | action), one per action name.
float64[] collision_probability

# Posterior expected loss of each action.
float64[] expected_loss

# Health bit field (meanings are listed in the bag's custom data, fewbeam.run_log).
uint32 health
"""

#: Type name -> .msg text of every non-standard type the bags use.
MSG_DEFINITIONS: dict[str, str] = {
    "marine_acoustic_msgs/msg/PingInfo": PING_INFO_MSG,
    "marine_acoustic_msgs/msg/SonarImageData": SONAR_IMAGE_DATA_MSG,
    IMAGE_TYPE: PROJECTED_SONAR_IMAGE_MSG,
    DECISION_TYPE: DECISION_MSG,
}


@cache
def typestore() -> Any:
    """A rosbags typestore with ROS 2 Humble's types plus :data:`MSG_DEFINITIONS`."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    types: dict[str, Any] = {}
    for name, text in MSG_DEFINITIONS.items():
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store
