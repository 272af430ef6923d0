"""Configuration files: reading TOML, command-line overrides, and one-line validation errors.

Configuration files (scenarios, campaigns, ``fewbeam live`` files) are TOML, read with
:mod:`tomllib` and validated with pydantic models. This module turns every way a file can be
wrong into a
:class:`~fewbeam.errors.ConfigError` whose message has one line per problem::

    <file>: <dotted.key>: <what was expected> (got <value>)

- a TOML syntax error names the line and column;
- an unknown key is reported with a "did you mean" suggestion (:mod:`difflib`);
- pydantic's error locations become dotted keys, with ``[i]`` for list items
  (``targets[0].radius_m``); the tag of a discriminated union is not part of the key.

Overrides of single keys (the CLI's ``--set key=value``) are parsed as TOML values
(:func:`parse_override`) and applied to the raw table before validation
(:func:`apply_overrides`), so they are checked exactly like the file. The dotted keys
themselves (:func:`split_key`, :func:`format_key`) are :mod:`fewbeam.settings`'s, which the
onboard core shares.

Examples
--------
>>> parse_override("vehicle.speed_mps=1.2")
('vehicle.speed_mps', 1.2)
>>> parse_override("sonar.layout=cross")
('sonar.layout', 'cross')
>>> apply_overrides({"a": {"b": 1}}, {"a.b": 2, "a.c": [1, 2]})
{'a': {'b': 2, 'c': [1, 2]}}
>>> split_key("targets[0].radius_m")
('targets', 0, 'radius_m')
"""

from __future__ import annotations

import copy
import difflib
import math
import os
import re
import tomllib
import types
import typing
import weakref
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Generic, TypeVar

import pydantic

from fewbeam.errors import ConfigError
from fewbeam.settings import Key, format_key, put_key, split_key

__all__ = [
    "ConfigProblem",
    "ConfigTable",
    "SourceRegistry",
    "apply_overrides",
    "format_key",
    "format_value",
    "is_config_name",
    "load_toml",
    "loads_toml",
    "parse_override",
    "parse_overrides",
    "raise_problems",
    "shipped_config_dir",
    "shipped_config_names",
    "split_key",
    "validate_config",
]

M = TypeVar("M", bound=pydantic.BaseModel)

Loc = Key

_TOML_POSITION = re.compile(r"\s*\(at line (\d+), column (\d+)\)\s*$")
_TOML_END = re.compile(r"\s*\(at end of document\)\s*$")
_BARE_WORD = re.compile(r"^[A-Za-z_][A-Za-z0-9_.+\-/]*$")


class ConfigProblem(typing.NamedTuple):
    """One problem in a configuration: where, what was expected, and what was found."""

    key: str
    expected: str
    got: str | None = None

    def line(self, source: str) -> str:
        """The problem as one line: ``<source>: <key>: <expected> (got <value>)``."""
        where = ": ".join(p for p in (source, self.key) if p)
        tail = f" (got {self.got})" if self.got is not None else ""
        return f"{where}: {self.expected}{tail}" if where else f"{self.expected}{tail}"


def raise_problems(problems: Sequence[ConfigProblem], source: str) -> None:
    """Raise one :class:`ConfigError` with one line per problem (nothing if there are none).

    The error's ``key`` is the first problem's key.
    """
    if not problems:
        return
    lines = [p.line(source) for p in problems]
    err = ConfigError("\n".join(lines))
    err.source = source
    err.key = problems[0].key
    raise err


# ----------------------------------------------------------------------------- reading
def loads_toml(text: str, source: str) -> dict[str, Any]:
    """Parse TOML text; a syntax error becomes a :class:`ConfigError` naming line and column.

    Parameters
    ----------
    text
        The TOML document.
    source
        Its origin for messages (usually the file name).

    Raises
    ------
    ConfigError
        The text is not valid TOML: ``<source>: line L, column C: invalid TOML: <reason>``.

    Examples
    --------
    >>> loads_toml("a = 1", "x.toml")
    {'a': 1}
    >>> loads_toml("a = 1\\nb = [1,\\nc = 2", "x.toml")
    Traceback (most recent call last):
    ...
    fewbeam.errors.ConfigError: x.toml: line 3, column 1: invalid TOML: Invalid value
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = str(exc)
        match = _TOML_POSITION.search(message)
        if match:
            reason = message[: match.start()]
            where = f"line {match.group(1)}, column {match.group(2)}"
        else:
            end = _TOML_END.search(message)
            reason = message[: end.start()] if end else message
            where = f"line {text.count(chr(10)) + 1} (end of document)"
        err = ConfigError(f"{where}: invalid TOML: {reason}", source=source)
        raise err from None


def load_toml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a TOML file (UTF-8).

    Raises
    ------
    ConfigError
        The file does not exist, cannot be read, is not UTF-8, or is not valid TOML.
    """
    p = Path(path)
    source = str(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise ConfigError("no such file", source=source) from None
    except IsADirectoryError:
        raise ConfigError("is a directory, expected a TOML file", source=source) from None
    except OSError as exc:
        raise ConfigError(f"cannot be read: {exc.strerror or exc}", source=source) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"byte {exc.start}: not UTF-8 text, expected a TOML file", source=source
        ) from None
    return loads_toml(text, source)


# --------------------------------------------------------------------------- overrides
def parse_override(text: str) -> tuple[str, Any]:
    """Parse one ``key=value`` override; the value is a TOML value.

    A value that is not valid TOML but is a bare word (``cross``, ``paper_9beam``) is taken
    as a string, so quotes are rarely needed on a command line.

    Raises
    ------
    ConfigError
        No ``=``, a malformed key, or a value that is neither TOML nor a bare word.

    Examples
    --------
    >>> parse_override("targets[0].centre_ned_m=[40, 0, 10]")
    ('targets[0].centre_ned_m', [40, 0, 10])
    >>> parse_override("scenario.seed = 7")
    ('scenario.seed', 7)
    """
    key, sep, value = text.partition("=")
    key, value = key.strip(), value.strip()
    if not sep or not key:
        raise ConfigError(f"--set {text!r}: expected key=value, e.g. 'vehicle.speed_mps=1.2'")
    split_key(key)
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        if _BARE_WORD.match(value):
            return key, value
        raise ConfigError(
            f"--set {key}: the value {value!r} is not a TOML value "
            '(a number, true/false, "text", [list] or {table})'
        ) from None
    return key, parsed


def parse_overrides(texts: Sequence[str]) -> dict[str, Any]:
    """Parse several ``key=value`` overrides (later ones win)."""
    out: dict[str, Any] = {}
    for text in texts:
        key, value = parse_override(text)
        out[key] = value
    return out


def apply_overrides(data: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of ``data`` with each dotted key of ``overrides`` set to its value.

    Missing tables on the way are created; a list index must exist already (or be the
    next index, which appends).

    Raises
    ------
    ConfigError
        A key walks through a value that is not a table or list, or an index is out of range.
    """
    out: dict[str, Any] = copy.deepcopy(dict(data))
    for key, value in overrides.items():
        parts = split_key(key)
        try:
            put_key(out, parts, copy.deepcopy(value))
        except ConfigError as exc:
            raise ConfigError(f"--set {key}: {exc}") from None
    return out


# ------------------------------------------------------------------------- validation
def format_value(value: object, limit: int = 60) -> str:
    """A short TOML-like rendering of a value for messages.

    >>> format_value("abc"), format_value(True), format_value((1, 2.5))
    ("'abc'", 'true', '[1, 2.5]')
    """
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, str):
        text = repr(value)
    elif isinstance(value, float) and not math.isfinite(value):
        text = "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    elif isinstance(value, list | tuple):
        text = "[" + ", ".join(format_value(v, limit) for v in value) + "]"
    elif isinstance(value, dict):
        text = "{" + ", ".join(f"{k} = {format_value(v, limit)}" for k, v in value.items()) + "}"
    else:
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _unwrap(tp: Any) -> list[Any]:
    """The concrete types a field annotation may hold (Annotated, Optional, unions)."""
    origin = typing.get_origin(tp)
    if origin is typing.Annotated:
        return _unwrap(typing.get_args(tp)[0])
    if origin is typing.Union or origin is types.UnionType:
        out: list[Any] = []
        for arg in typing.get_args(tp):
            out.extend(_unwrap(arg))
        return out
    return [tp]


def _tag_of(model: type[pydantic.BaseModel]) -> set[str]:
    """Literal values of a model's discriminator-like fields (``kind``, ``layout``, ``model``)."""
    tags: set[str] = set()
    for field in model.model_fields.values():
        ann = field.annotation
        if typing.get_origin(ann) is typing.Literal:
            tags.update(str(a) for a in typing.get_args(ann))
    return tags


def _resolve(root: type[pydantic.BaseModel], loc: Loc) -> tuple[Any, Loc]:
    """Walk ``loc`` from ``root``; return the type at its end and the loc without union tags."""
    current: list[Any] = [root]
    clean: list[str | int] = []
    for part in loc:
        models = [t for t in current if isinstance(t, type) and issubclass(t, pydantic.BaseModel)]
        if isinstance(part, str) and len(models) > 1:
            tagged = [m for m in models if part in _tag_of(m)]
            if tagged:  # a discriminated union's tag: pick the variant, not a key
                current = tagged
                continue
        nxt: list[Any] = []
        for t in current:
            if isinstance(part, str) and isinstance(t, type) and issubclass(t, pydantic.BaseModel):
                field = t.model_fields.get(part)
                if field is not None:
                    nxt.extend(_unwrap(field.annotation))
            elif isinstance(part, int):
                origin = typing.get_origin(t)
                args = typing.get_args(t)
                if origin in (tuple, list) and args:
                    item = (
                        args[0]
                        if (len(args) == 2 and args[1] is Ellipsis) or origin is list
                        else (args[part] if part < len(args) else args[-1])
                    )
                    nxt.extend(_unwrap(item))
        clean.append(part)
        current = nxt
    return current, tuple(clean)


def _allowed_keys(root: type[pydantic.BaseModel], parent: Loc) -> list[str]:
    types_at, _ = _resolve(root, parent)
    keys: list[str] = []
    for t in types_at:
        if isinstance(t, type) and issubclass(t, pydantic.BaseModel):
            keys.extend(k for k in t.model_fields if k not in keys)
    return keys


def _suggest(name: str, candidates: Sequence[str]) -> str | None:
    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return close[0] if close else None


def _expected(err: Mapping[str, Any]) -> str:
    kind: str = err["type"]
    ctx: Mapping[str, Any] = err.get("ctx") or {}
    simple = {
        "float_type": "expected a number",
        "float_parsing": "expected a number",
        "int_type": "expected an integer",
        "int_parsing": "expected an integer",
        "int_from_float": "expected an integer",
        "bool_type": "expected true or false",
        "bool_parsing": "expected true or false",
        "string_type": "expected a string",
        "tuple_type": "expected a list",
        "list_type": "expected a list",
        "dict_type": "expected a table",
        "model_type": "expected a table",
        "model_attributes_type": "expected a table",
        "finite_number": "expected a finite number",
        "missing": "required key is missing",
    }
    if kind in simple:
        return simple[kind]
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        op = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<"}.get(kind, "<=")
        bound = next(iter(ctx.values()), "?")
        return f"expected a value {op} {format_value(bound)}"
    if kind == "literal_error":
        return f"expected one of {ctx.get('expected', '?')}"
    if kind == "union_tag_invalid":
        return (
            f"expected one of {ctx.get('expected_tags', '?')} (got {format_value(ctx.get('tag'))})"
        )
    if kind in ("too_short", "too_long"):
        if ctx.get("min_length") == ctx.get("max_length") or kind == "too_long":
            n = ctx.get("max_length") if kind == "too_long" else ctx.get("min_length")
            if ctx.get("min_length") == ctx.get("max_length"):
                return f"expected a list of {n} items"
            return f"expected at most {n} items"
        return f"expected at least {ctx.get('min_length')} items"
    if kind == "string_pattern_mismatch":
        return f"expected a string matching {ctx.get('pattern')!r}"
    if kind == "value_error":
        msg = str(err.get("msg", ""))
        return msg.removeprefix("Value error, ")
    if kind == "assertion_error":
        return str(err.get("msg", "")).removeprefix("Assertion failed, ")
    msg = str(err.get("msg", kind))
    return msg[:1].lower() + msg[1:]


def _typo_pairs(
    root: type[pydantic.BaseModel], errors: Sequence[Mapping[str, Any]]
) -> dict[Loc, str]:
    """Each misspelled key paired with the required key of its table it was meant to be.

    Pairing a typo with the missing key it replaces makes a single typo a single line.
    """
    missing: dict[Loc, list[str]] = {}
    for err in errors:
        if err["type"] == "missing" and err["loc"] and isinstance(err["loc"][-1], str):
            _, clean = _resolve(root, tuple(err["loc"]))
            missing.setdefault(clean[:-1], []).append(str(clean[-1]))
    consumed: set[tuple[Loc, str]] = set()
    pairs: dict[Loc, str] = {}
    for err in errors:
        if err["type"] == "extra_forbidden" and err["loc"] and isinstance(err["loc"][-1], str):
            _, clean = _resolve(root, tuple(err["loc"]))
            free = [m for m in missing.get(clean[:-1], []) if (clean[:-1], m) not in consumed]
            pair = _suggest(str(clean[-1]), free)
            if pair:
                consumed.add((clean[:-1], pair))
                pairs[clean] = pair
    return pairs


def _unknown_key(
    root: type[pydantic.BaseModel], loc: Loc, clean: Loc, pairs: Mapping[Loc, str]
) -> ConfigProblem:
    """An unknown key, with the key it was probably meant to be or the keys there are."""
    allowed = _allowed_keys(root, loc[:-1])
    guess = pairs.get(clean) or _suggest(str(clean[-1]), allowed)
    expected = "unknown key"
    if guess:
        expected += f"; did you mean {guess!r}?"
    elif allowed:
        expected += f"; expected one of {', '.join(allowed)}"
    return ConfigProblem(format_key(clean), expected)


def _short_list(root: type[pydantic.BaseModel], loc: Loc, err: Mapping[str, Any]) -> ConfigProblem:
    """A fixed-length list (a position, a vector) with too few items."""
    parent_types, parent = _resolve(root, loc[:-1])
    sizes = [
        len(typing.get_args(t))
        for t in parent_types
        if typing.get_origin(t) is tuple and Ellipsis not in typing.get_args(t)
    ]
    n = sizes[0] if sizes else "more"
    return ConfigProblem(
        format_key(parent), f"expected a list of {n} items", format_value(err.get("input"))
    )


def _union_tag(types_at: Sequence[Any], clean: Loc, err: Mapping[str, Any]) -> ConfigProblem:
    """A discriminated union's tag (``kind``, ``layout``, ``model``) wrong or missing."""
    kind = err["type"]
    tag = str((err.get("ctx") or {}).get("discriminator", "kind")).strip("'")
    if kind == "union_tag_invalid":
        expected = _expected(err)
    else:
        options = [
            repr(a)
            for t in types_at
            if isinstance(t, type) and issubclass(t, pydantic.BaseModel) and tag in t.model_fields
            for a in typing.get_args(t.model_fields[tag].annotation)
        ]
        expected = f"required key is missing (one of {', '.join(options)})"
    return ConfigProblem(format_key((*clean, tag)), expected)


def _value_problem(
    root: type[pydantic.BaseModel],
    loc: Loc,
    clean: Loc,
    err: Mapping[str, Any],
    overridden: Sequence[Loc],
) -> ConfigProblem:
    """A value of the wrong type or out of range (or a table-level check naming its key)."""
    kind = err["type"]
    expected = _expected(err)
    if kind == "value_error":
        # a table-level check names its key first: "<key>: <expected> (got ...)"
        head, sep, rest = expected.partition(": ")
        if sep and head in _allowed_keys(root, loc):
            clean, expected = (*clean, head), rest
    got: str | None = None
    if kind != "missing" and "(got " not in expected:
        got = format_value(err.get("input"))
        if any(clean[: len(o)] == o for o in overridden):
            got += ", from --set"
    return ConfigProblem(format_key(clean), expected, got)


def _problems_from_validation(
    root: type[pydantic.BaseModel],
    exc: pydantic.ValidationError,
    overridden: Sequence[Loc] = (),
) -> list[ConfigProblem]:
    """One :class:`ConfigProblem` per pydantic error (unknown/missing pairs merged)."""
    errors = exc.errors(include_url=False)
    pairs = _typo_pairs(root, errors)
    consumed = {(clean[:-1], key) for clean, key in pairs.items()}
    problems: list[ConfigProblem] = []
    for err in errors:
        loc = tuple(err["loc"])
        types_at, clean = _resolve(root, loc)
        kind = err["type"]
        if kind == "missing" and clean and (clean[:-1], str(clean[-1])) in consumed:
            continue
        if kind == "extra_forbidden" and clean and isinstance(clean[-1], str):
            problem = _unknown_key(root, loc, clean, pairs)
        elif kind == "missing" and clean and isinstance(clean[-1], int):
            problem = _short_list(root, loc, err)
        elif kind in ("union_tag_invalid", "union_tag_not_found"):
            problem = _union_tag(types_at, clean, err)
        else:
            problem = _value_problem(root, loc, clean, err, overridden)
        if problem not in problems:  # a tuple too short gives one error per item
            problems.append(problem)
    return problems


def _listify(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _listify(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_listify(v) for v in value]
    return value


def validate_config(
    model: type[M],
    data: Mapping[str, Any],
    source: str,
    *,
    overrides: Mapping[str, Any] | None = None,
) -> M:
    """Validate a raw TOML table against a pydantic model, after applying ``overrides``.

    Parameters
    ----------
    model
        The pydantic model of the whole file (``extra="forbid"``).
    data
        The parsed TOML.
    source
        The file name, for messages.
    overrides
        Dotted keys and values (see :func:`apply_overrides`).

    Returns
    -------
    The validated model.

    Raises
    ------
    ConfigError
        One line per problem, ``<source>: <dotted.key>: <expected> (got <value>)``.
    """
    table = apply_overrides(_listify(dict(data)), overrides or {})
    try:
        return model.model_validate(table)
    except pydantic.ValidationError as exc:
        overridden = [split_key(k) for k in (overrides or {})]
        problems = _problems_from_validation(model, exc, overridden)
    raise_problems(problems, source)
    raise AssertionError("unreachable")  # pragma: no cover


class SourceRegistry(Generic[M]):
    """Which file each validated configuration came from, for error messages.

    Validated models are frozen and compare by value, so the origin cannot live on them; it
    is kept here by identity, weakly (an entry goes with its model).
    """

    def __init__(self) -> None:
        self._entries: dict[int, tuple[weakref.ref[M], str]] = {}

    def remember(self, model: M, source: str) -> None:
        """Record that ``model`` was loaded from ``source``."""
        key = id(model)
        self._entries[key] = (weakref.ref(model, lambda _: self._entries.pop(key, None)), source)

    def source(self, model: M, default: str) -> str:
        """Where ``model`` came from, or ``default`` when it was built in code."""
        entry = self._entries.get(id(model))
        if entry is not None and entry[0]() is model:
            return entry[1]
        return default


def _tuplify(value: Any) -> Any:
    if isinstance(value, list | tuple):
        return tuple(_tuplify(v) for v in value)
    return value


class ConfigTable(pydantic.BaseModel):
    """Base of every configuration table: frozen, strict, unknown keys rejected, TOML arrays
    as tuples (so validated configurations are hashable values)."""

    model_config = pydantic.ConfigDict(extra="forbid", frozen=True, strict=True)

    @pydantic.model_validator(mode="before")
    @classmethod
    def _arrays_as_tuples(cls, data: Any) -> Any:
        if isinstance(data, dict):
            return {k: _tuplify(v) for k, v in data.items()}
        return data


def shipped_config_dir(kind: str) -> Any:
    """The package folder of shipped configuration files of one kind (``"scenarios"``, ...)."""
    import importlib.resources

    return importlib.resources.files("fewbeam") / "data" / kind


def shipped_config_names(kind: str) -> list[str]:
    """Names (file stems) of the shipped configuration files of one kind, sorted."""
    return sorted(
        p.name.removesuffix(".toml")
        for p in shipped_config_dir(kind).iterdir()
        if p.name.endswith(".toml") and p.is_file()
    )


def is_config_name(path_or_name: str | os.PathLike[str]) -> bool:
    """Whether the argument names a shipped file (no path separator, no ``.toml``)."""
    text = os.fspath(path_or_name)
    return (
        isinstance(path_or_name, str)
        and "/" not in text
        and os.sep not in text
        and not text.endswith(".toml")
    )
