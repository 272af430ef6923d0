"""Sonar geometry (beams, fans, range bins) and the Ping input type."""

from fewbeam.sonar._geometry import Beam, SonarGeometry
from fewbeam.sonar._ping import Ping

__all__ = ["Beam", "Ping", "SonarGeometry"]
