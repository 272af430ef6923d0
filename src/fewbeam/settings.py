"""Settings as trees: dotted keys, changes to a tree of frozen dataclasses, and JSON.

The one home of the machinery every layer uses on settings:

- dotted keys (``decision.risk_tolerance``, ``targets[0].radius_m``): :func:`split_key`,
  :func:`format_key`, and :func:`put_key`, which sets one in a tree of tables and lists
  (the configuration files' ``--set key=value``, :func:`fewbeam.config.apply_overrides`);
  :func:`nest_keys` turns several into one nested table;
- :func:`replace_fields`: a tree of frozen dataclasses (:class:`fewbeam.AvoiderConfig` and
  its parts) with the fields named in a nested table replaced, at any depth
  (:meth:`fewbeam.AvoiderConfig.replace`, the replay's overrides);
- the settings JSON of the run logs: :func:`settings_json` writes a dataclass tree,
  :func:`settings_from_json` reads it back onto the defaults, with :func:`json_value_as`
  turning a JSON (or TOML) value back into the type of the field it sets.

Standard library only (and numpy's scalars written as numbers), so that the onboard core
can use it.

Examples
--------
>>> split_key("targets[0].radius_m")
('targets', 0, 'radius_m')
>>> nest_keys({"decision.c_d": 0.5, "decision.horizon_s": 10.0, "prior": 1e-5})
{'decision': {'c_d': 0.5, 'horizon_s': 10.0}, 'prior': 1e-05}
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import re
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

import numpy as np

from fewbeam.errors import ConfigError, FewbeamError

__all__ = [
    "Key",
    "format_key",
    "json_value_as",
    "nest_keys",
    "put_key",
    "rekey",
    "replace_fields",
    "settings_from_json",
    "settings_json",
    "split_key",
]

T = TypeVar("T")

#: A dotted key split into its parts: names, and list indices as integers.
Key = tuple[str | int, ...]

_KEY_PART = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


# --------------------------------------------------------------------------- dotted keys
def split_key(key: str) -> Key:
    """Split a dotted key into its parts; ``[i]`` or a numeric part is a list index.

    Raises
    ------
    ConfigError
        The key is empty or malformed.

    Examples
    --------
    >>> split_key("mission.waypoints_ned_m[2]")
    ('mission', 'waypoints_ned_m', 2)
    >>> split_key("targets.1.kind")
    ('targets', 1, 'kind')
    """
    text = key.strip()
    parts: list[str | int] = []
    pos = 0
    while pos < len(text):
        if text[pos] == "." and parts:
            pos += 1
        match = _KEY_PART.match(text, pos)
        if not match:
            raise ConfigError(f"malformed key {key!r}, expected e.g. 'vehicle.speed_mps'")
        name, index = match.groups()
        if index is not None:
            parts.append(int(index))
        elif name.isdigit():
            parts.append(int(name))
        else:
            parts.append(name.strip())
        pos = match.end()
    if not parts or isinstance(parts[0], int):
        raise ConfigError(f"malformed key {key!r}, expected e.g. 'vehicle.speed_mps'")
    return tuple(parts)


def format_key(loc: Key) -> str:
    """The dotted key of a location: names joined by dots, list indices as ``[i]``.

    >>> format_key(("targets", 0, "radius_m"))
    'targets[0].radius_m'
    """
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


def put_key(tree: dict[str, Any], parts: Key, value: object) -> None:
    """Set the value at ``parts`` in a tree of tables (dicts) and lists, in place.

    Missing tables on the way are created; a list index must exist already (or be the
    next index, which appends a table).

    Raises
    ------
    ConfigError
        The key walks through a value that is not a table or list, or an index is out of
        range; the message names where.

    Examples
    --------
    >>> tree = {"targets": [{"kind": "sphere"}]}
    >>> put_key(tree, ("targets", 0, "radius_m"), 0.5)
    >>> put_key(tree, ("lake", "bottom_depth_m"), 20.0)
    >>> tree
    {'targets': [{'kind': 'sphere', 'radius_m': 0.5}], 'lake': {'bottom_depth_m': 20.0}}
    """
    node: Any = tree
    for depth, part in enumerate(parts):
        here = format_key(parts[:depth]) or "the top level"
        if isinstance(part, int):
            if not isinstance(node, list):
                raise ConfigError(f"{here} is not a list, cannot index it")
            if part > len(node):
                raise ConfigError(f"index {part} is out of range ({here} has {len(node)} items)")
            if part == len(node):
                node.append({})
        elif not isinstance(node, dict):
            raise ConfigError(f"{here} is not a table, cannot set a key in it")
        if depth == len(parts) - 1:
            node[part] = value
            return
        inner = node[part] if isinstance(part, int) else node.get(part)
        if inner is None:
            inner = node[part] = {}
        node = inner


def nest_keys(changes: Mapping[str, object]) -> dict[str, Any]:
    """Dotted keys and their values as one nested table (later keys win).

    Raises
    ------
    ConfigError
        A malformed key, or a key set both as a value and as a table (``key`` names it).

    >>> nest_keys({"measurement.family": "lognormal", "boat_noise_rejection": False})
    {'measurement': {'family': 'lognormal'}, 'boat_noise_rejection': False}
    """
    out: dict[str, Any] = {}
    for key, value in changes.items():
        try:
            put_key(
                out, split_key(key), copy.deepcopy(value) if isinstance(value, Mapping) else value
            )
        except ConfigError as exc:
            raise ConfigError(str(exc), key=key) from None
    return out


# ------------------------------------------------------------------ dataclass trees
def replace_fields(
    obj: T,
    changes: Mapping[str, Any],
    *,
    strict: bool = True,
    convert: Callable[[Any, Any], Any] | None = None,
    name: str = "avoider",
) -> T:
    """A copy of the frozen dataclass ``obj`` with the fields in ``changes`` replaced.

    A value that is a table (a mapping) for a field holding a dataclass changes that
    part's fields in turn, at any depth; any other value replaces the field.

    Parameters
    ----------
    obj
        A dataclass instance (its ``__post_init__`` validates the result).
    changes
        Field names and values, nested as :func:`nest_keys` makes them.
    strict
        Reject an unknown name (else skip it: settings of a newer or foreign producer).
    convert
        ``convert(current, value)`` turns a value into the type of the field's current
        value (:func:`json_value_as` for JSON or TOML values); ``None`` keeps values as given.
    name
        What the settings are, for the message of an unknown top-level name.

    Raises
    ------
    ConfigError
        An unknown name (``no such <name> setting`` at the top, ``no such setting``
        inside a part; ``key`` is the dotted name), a plain value for a part, or a value
        the dataclass rejects (a part's error is re-raised under the dotted name of the
        field it names, ``decision.c_d``, or of the part).

    Examples
    --------
    >>> from fewbeam import AvoiderConfig
    >>> cfg = replace_fields(AvoiderConfig(), {"decision": {"c_d": 0.5}})
    >>> cfg.decision.c_d
    0.5
    >>> replace_fields(AvoiderConfig(), {"decision": {"cd": 0.5}})
    Traceback (most recent call last):
    ...
    fewbeam.errors.ConfigError: decision.cd: no such setting; settings: [...]
    """
    return _replaced(obj, changes, "", strict, convert, name)


def _replaced(
    obj: T,
    changes: Mapping[str, Any],
    path: str,
    strict: bool,
    convert: Callable[[Any, Any], Any] | None,
    name: str,
) -> T:
    assert dataclasses.is_dataclass(obj)  # for the type checker; fields() raises anyway
    names = sorted(f.name for f in dataclasses.fields(obj) if f.init)
    new: dict[str, Any] = {}
    for key, value in changes.items():
        where = f"{path}{key}"
        if key not in names:
            if strict:
                what = f"{name} setting" if not path else "setting"
                raise ConfigError(f"no such {what}; settings: {names}", key=where)
            continue
        current = getattr(obj, key)
        if dataclasses.is_dataclass(current) and isinstance(value, Mapping):
            new[key] = _replaced(current, value, f"{where}.", strict, convert, name)
        elif dataclasses.is_dataclass(current) and not isinstance(value, type(current)):
            raise ConfigError(f"is a table of settings, got {value!r}", key=where)
        else:
            new[key] = value if convert is None else convert(current, value)
    part = path.rstrip(".") or None
    try:
        return dataclasses.replace(obj, **new)  # type: ignore[type-var]
    except FewbeamError as exc:
        if part is None:
            raise
        if isinstance(exc, ConfigError) and exc.key:
            raise rekey(exc, _joined(part, exc.key)) from None
        raise ConfigError(str(exc), key=part) from None
    except TypeError as exc:
        raise ConfigError(f"a setting has the wrong type: {exc}", key=part) from None


def _joined(part: str, key: str) -> str:
    """``part.key``, without naming twice a part that names itself in its keys
    (``decision.trajectory_model`` and ``trajectory_model.pitch_rad``)."""
    head = part.rpartition(".")[2]
    if key.startswith(f"{head}."):
        return f"{part}{key.removeprefix(head)}"
    return f"{part}.{key}"


def rekey(exc: ConfigError, key: str | None) -> ConfigError:
    """The same problem under another key (a part's field by its dotted name, a file's key).

    >>> str(rekey(ConfigError("must be > 0", key="c_d"), "decision.c_d"))
    'decision.c_d: must be > 0'
    """
    where = ": ".join(p for p in (exc.source, exc.key) if p)
    text = str(exc)
    message = text.removeprefix(f"{where}: ") if where else text
    return ConfigError(message, source=exc.source, key=key)


# ----------------------------------------------------------------------------- JSON
def _jsonable(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, tuple | list):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, np.generic):
        return value.item()
    return value


def settings_json(settings: object) -> str:
    """A tree of dataclasses as JSON text, keys sorted (the run logs' ``settings_json``).

    Tuples become lists, and non-finite numbers the strings ``"inf"``, ``"-inf"``,
    ``"nan"`` (so the text is strict JSON); :func:`settings_from_json` reads it back.

    >>> from fewbeam.decision import TrajectoryModel
    >>> settings_json(TrajectoryModel())[:40]
    '{"full_control_speed_mps": 0.5, "hold_pi'
    """
    return json.dumps(_jsonable(settings), sort_keys=True)


def json_value_as(current: Any, value: Any) -> Any:
    """A JSON or TOML value in the type of the field's current value.

    Lists become tuples (of tuples where the field holds tuples), ``"inf"``, ``"nan"``
    become floats where the field is a float, and integers floats.

    >>> json_value_as(1.0, "inf"), json_value_as(1.0, 2), json_value_as((4, 4), [3, 5])
    (inf, 2.0, (3, 5))
    """
    if isinstance(current, tuple) and isinstance(value, list | tuple):
        first = current[0] if current else None
        return tuple(json_value_as(first, v) for v in value)
    if isinstance(current, float) and isinstance(value, str):
        try:
            return float(value)  # "inf", "nan" as settings_json writes them
        except ValueError:
            return value
    if isinstance(current, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def settings_from_json(text: str, defaults: T, *, name: str = "avoider") -> T:
    """The settings a :func:`settings_json` text records, over ``defaults``.

    Keys this version does not know (a newer or foreign producer) are ignored; the
    defaults fill what is missing.

    Raises
    ------
    ConfigError
        The text is not a JSON object, or a known setting has an invalid value.

    >>> from fewbeam.decision import TrajectoryModel
    >>> m = TrajectoryModel(yaw_tau_s=2.0)
    >>> settings_from_json(settings_json(m), TrajectoryModel()) == m
    True
    """
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"the recorded {name} settings are not JSON: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"the recorded {name} settings are not a JSON object")
    return replace_fields(defaults, data, strict=False, convert=json_value_as, name=name)
