"""Sonar geometry (beams, fans, range bins), beam patterns and the Ping input type."""

from fewbeam.sonar._geometry import Beam, SonarGeometry
from fewbeam.sonar._patterns import BeamPatterns
from fewbeam.sonar._ping import Ping

__all__ = ["Beam", "BeamPatterns", "Ping", "SonarGeometry"]
