"""The exception tree of fewbeam.

Every exception also subclasses a builtin, so callers that know nothing of fewbeam can
still catch what they expect (``except ValueError``)::

    FewbeamError(Exception)
    ├── InputError(ValueError)            bad values handed to a public function
    │   ├── GeometryError                 a sonar layout that cannot be built
    │   ├── PingError                     a ping whose time or levels are malformed
    │   └── NavStateError                 navigation values of the wrong type or sign
    ├── ConfigError(ValueError)           a configuration value or file key is wrong
    ├── FileFormatError(ValueError)       a log, bag or results file is malformed
    └── CampaignError(RuntimeError)       a Monte Carlo campaign cannot go on

Messages say what was wrong, where (file, key, beam, position) and what was expected.
"""

from __future__ import annotations

__all__ = [
    "CampaignError",
    "ConfigError",
    "FewbeamError",
    "FileFormatError",
    "GeometryError",
    "InputError",
    "NavStateError",
    "PingError",
]


class FewbeamError(Exception):
    """Base class of every error that fewbeam raises on purpose."""


class InputError(FewbeamError, ValueError):
    """A value handed to a public function is malformed or out of range."""


class GeometryError(InputError):
    """A sonar layout is inconsistent (overlapping sectors, bad widths, no bins, ...)."""


class PingError(InputError):
    """A ping's time or level array is malformed."""


class NavStateError(InputError):
    """A navigation field has the wrong type, is not finite, or has a negative spread."""


class ConfigError(FewbeamError, ValueError):
    """A configuration value or a key of a configuration file is wrong.

    Parameters
    ----------
    message
        What was wrong and what was expected.
    source
        The file (or other origin) the value came from, if any.
    key
        The dotted key of the offending value, if any.
    """

    def __init__(self, message: str, *, source: str | None = None, key: str | None = None):
        self.source = source
        self.key = key
        where = ": ".join(part for part in (source, key) if part)
        super().__init__(f"{where}: {message}" if where else message)


class FileFormatError(FewbeamError, ValueError):
    """A run log, ROS 2 bag or results file is malformed.

    Parameters
    ----------
    message
        What is missing or wrong.
    path
        The file.
    position
        Where in the file the fault was found (a message index, a group, a byte offset).
    """

    def __init__(self, message: str, *, path: str, position: str | None = None):
        self.path = path
        self.position = position
        where = f"{path} at {position}" if position else path
        super().__init__(f"{where}: {message}")


class CampaignError(FewbeamError, RuntimeError):
    """A Monte Carlo campaign cannot continue (its results file is foreign, ...)."""
