"""Replay settings: a sensitivity and avoider overrides, and the configuration they make.

A replay starts from the avoider settings the run was recorded with (the log's
``Avoidance.settings_json``, the defaults when there is none), sets the sensitivity Δ and
applies ``--set key=value`` overrides whose keys are :class:`fewbeam.AvoiderConfig` field
names, dotted into its parts at any depth (``measurement.family``,
``decision.trajectory_model.yaw_rate_std_rps``); a leading ``avoider.`` is accepted.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal

from fewbeam.avoider import PAPER_METHOD, AvoiderConfig
from fewbeam.checks import PYTHON_REAL, positive
from fewbeam.errors import ConfigError
from fewbeam.settings import json_value_as, nest_keys, replace_fields

__all__ = [
    "METHODS",
    "Method",
    "ReplaySetting",
    "avoider_config",
    "config_from_settings_json",
    "parse_sets",
]

#: How a setting decides: ``"paper"`` applies :data:`fewbeam.avoider.PAPER_METHOD` (the
#: paper's per-beam evidence and memoryless choice) to the recorded settings before the
#: overrides; ``"toolkit"`` keeps the recorded settings (fewbeam's default avoider).
Method = Literal["paper", "toolkit"]
METHODS: tuple[str, ...] = ("paper", "toolkit")


def _frozen_mapping(value: Mapping[str, Any]) -> Mapping[str, Any]:
    return MappingProxyType(dict(value))


@dataclass(frozen=True)
class ReplaySetting:
    """One setting to replay a run with.

    Parameters
    ----------
    sensitivity_db
        Δ (dB, >= 0), or ``None`` to keep the recorded (or overridden) value.
    overrides
        Avoider settings by dotted name (``{"boat_noise_rejection": True}``); values as
        TOML gives them.
    label
        Name in figures and the summary; default from Δ and the overrides.
    method
        ``"toolkit"`` (default): the recorded settings; ``"paper"``: the paper's method
        over them (:data:`METHODS`). The overrides apply last in both.

    Raises
    ------
    ConfigError
        ``sensitivity_db`` negative or not finite, an override key that is not a string,
        or an unknown method.

    Examples
    --------
    >>> ReplaySetting(4.0).name
    '4 dB'
    >>> ReplaySetting(4.0, {"boat_noise_rejection": True}).name
    '4 dB, boat_noise_rejection=true'
    """

    sensitivity_db: float | None = None
    overrides: Mapping[str, Any] = field(default_factory=dict)
    label: str | None = None
    method: Method = "toolkit"

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ConfigError(
                f"must be one of {', '.join(METHODS)}, got {self.method!r}", key="method"
            )
        s = self.sensitivity_db
        if s is not None:
            positive(
                s,
                "sensitivity_db",
                allow_zero=True,
                error=ConfigError,
                kinds=PYTHON_REAL,
                message="must be a finite number of dB >= 0, got {value!r}",
            )
            object.__setattr__(self, "sensitivity_db", float(s))
        for key in self.overrides:
            if not isinstance(key, str) or not key:
                raise ConfigError(f"override keys must be non-empty strings, got {key!r}")
        object.__setattr__(self, "overrides", _frozen_mapping(self.overrides))

    @property
    def name(self) -> str:
        """The label, or one made from Δ and the overrides."""
        if self.label:
            return self.label
        parts = [] if self.sensitivity_db is None else [f"{self.sensitivity_db:g} dB"]
        parts += [f"{k}={json.dumps(v)}" for k, v in self.overrides.items()]
        return ", ".join(parts) or "recorded settings"


def parse_sets(texts: Sequence[str]) -> dict[str, Any]:
    """``key=value`` strings to overrides, the values parsed as TOML (later ones win).

    >>> parse_sets(["boat_noise_rejection=true", "decision.risk_tolerance=0.2"])
    {'boat_noise_rejection': True, 'decision.risk_tolerance': 0.2}

    Raises
    ------
    ConfigError
        A text without ``=`` or with a value that is not TOML.
    """
    from fewbeam.config import parse_overrides

    return parse_overrides(texts)


def config_from_settings_json(text: str) -> AvoiderConfig:
    """The :class:`AvoiderConfig` a run log's ``settings_json`` records.

    Keys this version does not know (a newer or foreign producer) are ignored; the
    defaults fill what is missing.

    >>> from fewbeam.scenario import settings_json
    >>> cfg = AvoiderConfig().replace(**{"measurement.sensitivity_db": 4.0})
    >>> config_from_settings_json(settings_json(cfg)) == cfg
    True

    Raises
    ------
    ConfigError
        The text is not a JSON object, or a known setting has an invalid value.
    """
    return AvoiderConfig.from_json(text)


def avoider_config(base: AvoiderConfig, setting: ReplaySetting) -> AvoiderConfig:
    """``base`` (with the paper's method for ``method="paper"``) with the setting's overrides
    applied, then its sensitivity.

    >>> cfg = avoider_config(AvoiderConfig(), ReplaySetting(4.0, {"boat_noise_rejection": True}))
    >>> cfg.measurement.sensitivity_db, cfg.boat_noise_rejection
    (4.0, True)
    >>> avoider_config(AvoiderConfig(), ReplaySetting(7.0, method="paper")).measurement.attribution
    'per_beam'

    Raises
    ------
    ConfigError
        An unknown key (the error's ``key`` names it, with the settings there are) or an
        invalid value.
    """
    overrides = dict(setting.overrides)
    if setting.method == "paper":
        overrides = {**PAPER_METHOD, **overrides}
    overrides = {k.removeprefix("avoider."): v for k, v in overrides.items()}
    if setting.sensitivity_db is not None:
        overrides["measurement.sensitivity_db"] = setting.sensitivity_db
    return replace_fields(base, nest_keys(overrides), convert=json_value_as)
