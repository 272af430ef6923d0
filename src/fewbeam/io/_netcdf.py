"""Run logs as NetCDF4 files (xarray), groups after echopype's use of ICES SONAR-netCDF4.

The layout is documented variable by variable in ``docs/run-log-format.md``. Writes are
atomic: the file is written beside its destination under a temporary name and moved into
place with :func:`os.replace`, so a reader never sees half a log.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from fewbeam.errors import FewbeamError, FileFormatError, InputError
from fewbeam.io._files import atomic_path
from fewbeam.io._runlog import (
    NAV_FIELDS,
    NO_ACTION,
    Avoidance,
    Environment,
    Navigation,
    Provenance,
    RawCounts,
    RunLog,
    Truth,
)
from fewbeam.sonar import Beam, SonarGeometry

__all__ = [
    "FORMAT_VERSION",
    "LEVEL_LIMIT_DB",
    "LEVEL_STEP_DB",
    "LevelEncoding",
    "read_run_log",
    "write_run_log",
]

#: Version of the run-log layout written by this module. ``2.0``: levels packed as int16
#: and per-ping arrays zlib-compressed in chunks of pings; ``1.0`` files (float64 levels,
#: uncompressed) still read.
FORMAT_VERSION = "2.0"

#: How :func:`write_run_log` stores ``echo_level_db``: ``"int16"`` packed (CF
#: ``scale_factor``, :data:`LEVEL_STEP_DB` steps) or ``"float64"`` (lossless).
LevelEncoding = Literal["int16", "float64"]

#: Quantisation step of packed levels (dB): 2**-6 dB = 0.015625 dB. A power of two, so
#: unpacking ``code * step`` is exact and every level on the 1/64 dB grid (whole, half or
#: quarter dB, say) round-trips bit for bit; others to within half a step. Of the order of
#: the EK60's 10 log10(2) / 256 ≈ 0.012 dB power step (``docs/run-log-format.md``).
LEVEL_STEP_DB = 2.0**-6

#: Largest magnitude a packed level may have (dB): 32767 steps, 511.984375 dB. Code
#: -32768 is the ``_FillValue`` (NaN, a missing sample).
LEVEL_LIMIT_DB = 32767 * LEVEL_STEP_DB

#: Code of a missing (NaN) level, the packed variable's ``_FillValue``.
LEVEL_FILL = np.int16(-32768)

#: Pings per HDF5 chunk of the per-ping arrays (10 s at 10 pings per second; 394 kB of
#: int16 levels for the prototype's 9 x 219 samples before compression).
PING_CHUNK = 100

#: zlib level of the compressed arrays (with the HDF5 shuffle filter): on the claytor demo
#: log, 4 is within about 1 % of 9 in size at under half its time.
ZLIB_LEVEL = 4

BEAM_GROUP = "Sonar/Beam_group1"
BODY_FRAME = "body frame: x forward, y starboard, z down (right-handed)"

# field -> (variable, units, long_name, standard_name or None)
NAV_VARIABLES: dict[str, tuple[str, str, str, str | None]] = {
    "north_m": ("north", "m", "position north of the datum (world NED x)", None),
    "east_m": ("east", "m", "position east of the datum (world NED y)", None),
    "depth_m": ("depth", "m", "depth of the sonar below the surface", "depth"),
    "roll_rad": ("roll", "rad", "roll, positive starboard down", "platform_roll"),
    "pitch_rad": ("pitch", "rad", "pitch, positive nose up", "platform_pitch"),
    "heading_rad": ("heading", "rad", "heading, clockwise from north", "platform_yaw"),
    "speed_mps": ("speed", "m s-1", "velocity through the water along body x (surge)", None),
    "sway_mps": ("sway", "m s-1", "velocity through the water along body y (sway)", None),
    "heave_mps": ("heave", "m s-1", "velocity through the water along body z (heave, down)", None),
    "yaw_rate_rps": ("yaw_rate", "rad s-1", "yaw rate, positive to starboard", "platform_yaw_rate"),
    "pitch_rate_rps": (
        "pitch_rate",
        "rad s-1",
        "pitch rate, positive nose up",
        "platform_pitch_rate",
    ),
    "altitude_m": (
        "altitude",
        "m",
        "height of the sonar above the bottom",
        "height_above_sea_floor",
    ),
}

# field -> (variable, units, long_name, standard_name or None)
ENV_VARIABLES: dict[str, tuple[str, str, str, str | None]] = {
    "sound_speed_mps": ("sound_speed", "m s-1", "sound speed", "speed_of_sound_in_sea_water"),
    "absorption_db_per_km": ("absorption", "dB km-1", "absorption at the sonar frequency", None),
    "temperature_c": (
        "temperature",
        "degree_Celsius",
        "water temperature",
        "sea_water_temperature",
    ),
    "salinity_psu": ("salinity", "1e-3", "practical salinity", "sea_water_practical_salinity"),
    "frequency_hz": ("frequency", "Hz", "sonar centre frequency", None),
}

COUNT_ATTRS = ("scale_db_per_count", "offset_db", "tvg_spreading_db", "tvg_absorption_db_per_m")


def _attrs(
    units: str | None, long_name: str, standard_name: str | None = None, **extra: Any
) -> dict[str, Any]:
    out: dict[str, Any] = {"long_name": long_name}
    if units is not None:
        out["units"] = units
    if standard_name:
        out["standard_name"] = standard_name
    out.update(extra)
    return out


def _ping_time_var(log: RunLog) -> tuple[str, npt.NDArray[np.float64], dict[str, Any]]:
    return (
        "ping_time",
        log.ping_time_s,
        _attrs("s", "time of ping transmission (vehicle clock)", axis="T"),
    )


def pack_levels_db(level_db: npt.NDArray[np.float64]) -> npt.NDArray[np.int16]:
    """Levels (dB) as int16 codes of :data:`LEVEL_STEP_DB`, NaN as :data:`LEVEL_FILL`.

    ``code = round(level / step)`` (half to even), so ``|code * step - level| <= step / 2``.

    Raises
    ------
    InputError
        A level is infinite or its magnitude exceeds :data:`LEVEL_LIMIT_DB`; the message
        names the first such sample (ping, beam, bin) and its value.

    Examples
    --------
    >>> pack_levels_db(np.array([0.0, 100.25, -3.0, np.nan])).tolist()
    [0, 6416, -192, -32768]
    """
    lv = np.asarray(level_db, dtype=np.float64)
    missing = np.isnan(lv)
    bad = ~missing & ~(np.abs(lv) <= LEVEL_LIMIT_DB)
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        raise InputError(
            f"level {float(lv[where])!r} dB at (ping, beam, bin) {where} is outside the "
            f"packed range [-{LEVEL_LIMIT_DB}, {LEVEL_LIMIT_DB}] dB "
            f"({int(bad.sum())} such samples); write with level_encoding='float64' to keep it"
        )
    codes = np.rint(np.where(missing, 0.0, lv) / LEVEL_STEP_DB).astype(np.int16)
    codes[missing] = LEVEL_FILL
    return codes


def _chunked(ds: Any, dim: str, n: int, enc: dict[str, dict[str, Any]]) -> None:
    """Add zlib, shuffle and chunks of :data:`PING_CHUNK` along ``dim`` to ``enc``."""
    for name, var in ds.variables.items():
        if dim not in var.dims or var.dtype.kind not in "iuf":
            continue
        chunks = tuple(
            max(1, min(n, PING_CHUNK)) if d == dim else int(ds.sizes[d]) for d in var.dims
        )
        enc.setdefault(str(name), {}).update(
            zlib=True, complevel=ZLIB_LEVEL, shuffle=True, chunksizes=chunks
        )


# ------------------------------------------------------------------------------------ write
#: One group of the file: its path (``None``: the root), its dataset and its encoding.
_Group = tuple[str | None, Any, dict[str, dict[str, Any]]]


def _datasets(log: RunLog, level_encoding: LevelEncoding = "int16") -> list[_Group]:
    """The groups of ``log``'s file, in the order they are written (parents first)."""
    groups = [
        _root_dataset(log.provenance),
        _sonar_dataset(),
        _beam_group_dataset(log, level_encoding),
        _platform_dataset(log.navigation),
    ]
    if log.environment is not None:
        groups.append(_environment_dataset(log.environment))
    if log.avoidance is not None:
        groups.append(_avoidance_dataset(log, log.avoidance))
    if log.truth is not None:
        groups.append(_truth_dataset(log, log.truth))
    groups.append(_provenance_dataset(log.provenance))
    return groups


def _root_dataset(p: Provenance) -> _Group:
    """The root group: conventions and global attributes, no variables."""
    import xarray as xr

    root = xr.Dataset(
        attrs={
            "Conventions": "CF-1.8, SONAR-netCDF4-1.0, ACDD-1.3",
            "title": f"fewbeam run log: {p.source}",
            "keywords": "forward-looking sonar, collision avoidance, AUV",
            "date_created": p.created_utc,
            "fewbeam_run_log_version": FORMAT_VERSION,
            "sonar_convention_name": "SONAR-netCDF4",
            "sonar_convention_version": "1.0",
        }
    )
    return None, root, {}


def _sonar_dataset() -> _Group:
    """The ``Sonar`` group: what kind of sonar, and its one beam group."""
    import xarray as xr

    sonar = xr.Dataset(
        attrs={
            "sonar_type": "forward-looking sonar (few beams)",
            "beam_group_descr": "Beam_group1: all beams of the sonar",
        }
    )
    return "Sonar", sonar, {}


def _beam_group_dataset(log: RunLog, level_encoding: LevelEncoding) -> _Group:
    """The ``Sonar/Beam_group1`` group: the geometry and the per-ping echoes."""
    import xarray as xr

    g = log.geometry
    data = _beam_variables(g)
    if log.level_db is not None:
        data["echo_level_db"] = _level_variable(log.level_db, level_encoding)
    if log.counts is not None:
        data["backscatter_counts"] = _counts_variable(log.counts)
    coords = {
        "ping_time": _ping_time_var(log),
        "beam": ("beam", np.array(g.beam_names, dtype=object), _attrs(None, "beam name")),
        "range_sample": (
            "range_sample",
            np.arange(g.n_bins, dtype=np.int32),
            _attrs("1", "range sample (bin) index, 0 nearest"),
        ),
    }
    beam = xr.Dataset(
        {k: xr.Variable(*v) for k, v in data.items()},
        coords={k: xr.Variable(*v) for k, v in coords.items()},
        attrs={
            "beam_mode": "vertical and horizontal fans",
            "max_range_m": g.max_range_m,
            "bin_length_m": g.bin_length_m,
            "ping_interval_s": float(g.ping_interval_s),
            "contour_db": float(g.contour_db),
            "beam_direction_frame": BODY_FRAME,
        },
    )
    enc = _beam_group_encoding(beam)
    _chunked(beam, "ping_time", log.n_pings, enc)
    return BEAM_GROUP, beam, enc


def _beam_variables(g: SonarGeometry) -> dict[str, Any]:
    """Per-beam directions, widths and fans, and the range of each sample, as variables."""
    units = np.array(g.beam_unit_vectors_body)
    data: dict[str, Any] = {
        f"beam_direction_{c}": (
            "beam",
            units[:, k],
            _attrs("1", f"beam axis, body {c} component", comment=BODY_FRAME),
        )
        for k, c in enumerate("xyz")
    }
    data["beam_azimuth"] = (
        "beam",
        np.array([b.azimuth_rad for b in g.beams]),
        _attrs("rad", "beam centre azimuth, positive to starboard"),
    )
    data["beam_elevation"] = (
        "beam",
        np.array([b.elevation_rad for b in g.beams]),
        _attrs("rad", "beam centre elevation, positive up"),
    )
    data["beamwidth_azimuth"] = (
        "beam",
        np.array([b.azimuth_width_rad for b in g.beams]),
        _attrs("rad", "full beam width in azimuth at the contour", contour_db=g.contour_db),
    )
    data["beamwidth_elevation"] = (
        "beam",
        np.array([b.elevation_width_rad for b in g.beams]),
        _attrs("rad", "full beam width in elevation at the contour", contour_db=g.contour_db),
    )
    data["beam_fans"] = (
        "beam",
        np.array(["".join(b.fans) for b in g.beams], dtype=object),
        _attrs(None, "fans of the beam: H (horizontal), V (vertical) or HV"),
    )
    data["echo_range"] = (
        "range_sample",
        np.array(g.bin_centres_m),
        _attrs("m", "range of the range-sample centre"),
    )
    return data


def _level_variable(
    level_db: npt.NDArray[np.float64], level_encoding: LevelEncoding
) -> tuple[tuple[str, str, str], npt.NDArray[Any], dict[str, Any]]:
    """``echo_level_db``: packed as int16 codes, or float64 as recorded."""
    dims = ("ping_time", "beam", "range_sample")
    if level_encoding == "int16":
        return (
            dims,
            pack_levels_db(level_db),
            _attrs(
                "dB re 1 uPa",
                "received level (_FillValue: missing sample)",
                scale_factor=LEVEL_STEP_DB,
                add_offset=0.0,
                comment=f"packed: level = code * scale_factor + add_offset, within "
                f"{LEVEL_STEP_DB / 2} dB of the recorded level; code {int(LEVEL_FILL)} "
                "(_FillValue) is NaN, a missing sample",
            ),
        )
    return dims, level_db, _attrs("dB re 1 uPa", "received level (NaN: missing sample)")


def _counts_variable(
    c: RawCounts,
) -> tuple[tuple[str, str, str], npt.NDArray[Any], dict[str, Any]]:
    """``backscatter_counts``: the raw samples, with their conversion to dB as attributes."""
    return (
        ("ping_time", "beam", "range_sample"),
        c.counts,
        _attrs(
            "1",
            "raw sample values as delivered by the sonar",
            comment="level_db = counts * scale_db_per_count + offset_db - "
            "(tvg_spreading_db * log10(r / 1 m) + 2 * tvg_absorption_db_per_m * r)",
            **{k: float(getattr(c, k)) for k in COUNT_ATTRS},  # type: ignore[arg-type]
        ),
    )


def _beam_group_encoding(beam: Any) -> dict[str, dict[str, Any]]:
    """No ``_FillValue`` on the float variables; packed levels' fill is :data:`LEVEL_FILL`."""
    enc: dict[str, dict[str, Any]] = {}
    for name in (
        "echo_level_db",
        "echo_range",
        "ping_time",
        *[str(k) for k in beam.data_vars if str(k).startswith("beam")],
    ):
        if name in beam.variables and beam[name].dtype.kind == "f":
            enc[name] = {"_FillValue": None}
    if "echo_level_db" in beam.variables and beam["echo_level_db"].dtype == np.int16:
        enc["echo_level_db"] = {"_FillValue": LEVEL_FILL}
    return enc


def _platform_dataset(nav: Navigation) -> _Group:
    """The ``Platform`` group: navigation on its own time axis ``time1``."""
    import xarray as xr

    nav_vars = {
        NAV_VARIABLES[f][0]: xr.Variable("time1", nav.column(f), _attrs(*NAV_VARIABLES[f][1:]))
        for f in NAV_FIELDS
    }
    platform = xr.Dataset(
        nav_vars,
        coords={
            "time1": xr.Variable(
                "time1", nav.t_s, _attrs("s", "time of navigation sample (vehicle clock)", axis="T")
            )
        },
        attrs={
            "description": "navigation on its own time axis; NaN where unknown",
            "frames": "position in world NED; velocities along body axes (x fwd, y stbd, z down)",
        },
    )
    enc: dict[str, dict[str, Any]] = {str(k): {"_FillValue": None} for k in platform.variables}
    _chunked(platform, "time1", nav.n_nav, enc)
    return "Platform", platform, enc


def _environment_dataset(e: Environment) -> _Group:
    """The ``Environment`` group: scalar water properties and the sonar frequency."""
    import xarray as xr

    env = xr.Dataset(
        {
            ENV_VARIABLES[f][0]: xr.Variable((), getattr(e, f), _attrs(*ENV_VARIABLES[f][1:]))
            for f in ENV_VARIABLES
        }
    )
    return "Environment", env, {str(k): {"_FillValue": None} for k in env.variables}


def _provenance_dataset(p: Provenance) -> _Group:
    """The ``Provenance`` group: version, source, seed, configuration and notes."""
    import xarray as xr

    prov = xr.Dataset(
        {
            "configuration": xr.Variable(
                (),
                np.array(p.configuration_json, dtype=object),
                _attrs(None, "configuration of the run", content_type="application/json"),
            ),
        },
        attrs={
            "fewbeam_version": p.fewbeam_version,
            "source": p.source,
            "created_utc": p.created_utc,
            "seed": "" if p.seed is None else str(p.seed),
        },
    )
    if p.notes:
        prov["notes"] = xr.Variable(
            "note",
            np.array(p.notes, dtype=object),
            _attrs(None, "notes (e.g. faults found on import)"),
        )
    return "Provenance", prov, {}


def _avoidance_dataset(log: RunLog, av: Avoidance) -> _Group:
    import xarray as xr

    n_act = len(av.action_names)
    flag_values = np.arange(n_act, dtype=np.int8)
    meanings = " ".join(av.action_names)

    def action_var(codes: npt.NDArray[np.int8], long_name: str) -> Any:
        return xr.Variable(
            "ping_time",
            codes,
            _attrs(
                None,
                long_name,
                flag_values=flag_values,
                flag_meanings=meanings,
                comment="-1 (_FillValue): no decision at this ping",
            ),
        )

    health_attrs = _attrs(None, "avoider health bit field")
    if av.health_flag_names:
        health_attrs["flag_masks"] = np.uint32(1) << np.arange(
            len(av.health_flag_names), dtype=np.uint32
        )
        health_attrs["flag_meanings"] = " ".join(av.health_flag_names)
    ds = xr.Dataset(
        {
            "commanded_action": action_var(av.action_index, "action commanded at this ping"),
            "best_action": action_var(av.best_action_index, "action of least expected loss"),
            "takeover": xr.Variable(
                "ping_time",
                av.takeover.astype(np.uint8),
                _attrs(
                    None,
                    "avoider has control",
                    flag_values=np.array([0, 1], dtype=np.uint8),
                    flag_meanings="helm avoider",
                ),
            ),
            "collision_probability": xr.Variable(
                ("ping_time", "action"),
                av.collision_probability,
                _attrs("1", "P(collision | action)"),
            ),
            "expected_loss": xr.Variable(
                ("ping_time", "action"),
                av.expected_loss,
                _attrs("1", "posterior expected loss of the action"),
            ),
            "health": xr.Variable("ping_time", av.health, health_attrs),
        },
        coords={
            "ping_time": _ping_time_var(log),
            "action": xr.Variable(
                "action", np.array(av.action_names, dtype=object), _attrs(None, "action name")
            ),
        },
        attrs={
            "settings": av.settings_json,
            "settings_content_type": "application/json",
            "health_flag_names_json": json.dumps(list(av.health_flag_names)),
        },
    )
    enc: dict[str, dict[str, Any]] = {
        "commanded_action": {"_FillValue": np.int8(-1)},
        "best_action": {"_FillValue": np.int8(-1)},
        "collision_probability": {"_FillValue": None},
        "expected_loss": {"_FillValue": None},
        "ping_time": {"_FillValue": None},
    }
    _chunked(ds, "ping_time", log.n_pings, enc)
    return "Avoidance", ds, enc


def _truth_dataset(log: RunLog, tr: Truth) -> _Group:
    import xarray as xr

    ds = xr.Dataset(
        {
            "target_kind": xr.Variable(
                "target", np.array(tr.target_kinds, dtype=object), _attrs(None, "kind of target")
            ),
            "target_position": xr.Variable(
                ("ping_time", "target", "ned"),
                tr.target_position_ned_m,
                _attrs("m", "target reference point, world NED"),
            ),
            "clearance": xr.Variable(
                "ping_time",
                tr.clearance_m,
                _attrs("m", "distance from hull to nearest target surface"),
            ),
            "target_clearance": xr.Variable(
                ("ping_time", "target"),
                tr.target_clearance_m,
                _attrs("m", "distance from hull to target surface"),
            ),
        },
        coords={
            "ping_time": _ping_time_var(log),
            "target": xr.Variable(
                "target", np.array(tr.target_names, dtype=object), _attrs(None, "target name")
            ),
            "ned": xr.Variable(
                "ned",
                np.array(["north", "east", "down"], dtype=object),
                _attrs(None, "world NED axis"),
            ),
        },
    )
    enc: dict[str, dict[str, Any]] = {
        k: {"_FillValue": None}
        for k in ("target_position", "clearance", "target_clearance", "ping_time")
    }
    _chunked(ds, "ping_time", log.n_pings, enc)
    return "Truth", ds, enc


def write_run_log(
    path: str | os.PathLike[str], log: RunLog, *, level_encoding: LevelEncoding = "int16"
) -> Path:
    """Write ``log`` to ``path`` as a NetCDF4 run log, atomically.

    The per-ping arrays are zlib-compressed (with shuffle) in chunks of :data:`PING_CHUNK`
    pings along an unlimited ``ping_time``; everything but packed levels round-trips bit
    for bit.

    Parameters
    ----------
    path
        Destination file (conventionally ``*.nc``); an existing file is replaced.
    log
        The run.
    level_encoding
        ``"int16"`` (default): levels packed in steps of :data:`LEVEL_STEP_DB`, read back
        within half a step (NaN exactly). ``"float64"``: levels stored as they are.

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    InputError
        ``level_encoding`` is unknown, or ``"int16"`` and a level's magnitude exceeds
        :data:`LEVEL_LIMIT_DB` (nothing is written).
    FileFormatError
        The file cannot be written (the temporary file is removed; ``path`` is untouched).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from fewbeam.io import Navigation, Provenance, RunLog, read_run_log
    >>> g = SonarGeometry.single_beam(n_bins=4)
    >>> log = RunLog(g, [0.0], Navigation([0.0]), Provenance("0.1.0", "doc",
    ...              "2025-01-01T00:00:00+00:00"), level_db=np.zeros((1, 1, 4)))
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = write_run_log(pathlib.Path(d) / "run.nc", log)
    ...     read_run_log(p).level_db.shape
    (1, 1, 4)
    """
    if not isinstance(log, RunLog):
        raise TypeError(f"write_run_log needs a RunLog, got {type(log).__name__}")
    if level_encoding not in ("int16", "float64"):
        raise InputError(f"level_encoding must be 'int16' or 'float64', got {level_encoding!r}")
    datasets = _datasets(log, level_encoding)
    dest = Path(path)
    try:
        with atomic_path(dest, make_parents=False) as tmp:
            mode = "w"
            for group, ds, enc in datasets:
                ds.to_netcdf(
                    tmp,
                    mode=mode,
                    group=group,
                    engine="netcdf4",
                    format="NETCDF4",
                    encoding=enc,
                    unlimited_dims=[d for d in ("ping_time", "time1") if d in ds.dims],
                )
                mode = "a"
    except (OSError, RuntimeError, ValueError) as exc:
        raise FileFormatError(f"cannot write run log: {exc}", path=str(dest)) from exc
    return dest


# ------------------------------------------------------------------------------------- read
def _groups(path: Path) -> set[str]:
    import netCDF4

    try:
        with netCDF4.Dataset(path, "r") as nc:
            found: set[str] = set()

            def walk(grp: Any, prefix: str) -> None:
                for name, sub in grp.groups.items():
                    full = f"{prefix}{name}"
                    found.add(full)
                    walk(sub, full + "/")

            walk(nc, "")
            return found
    except (OSError, RuntimeError) as exc:
        raise FileFormatError(f"not a NetCDF4 file ({exc})", path=str(path)) from None


def _open(path: Path, group: str) -> Any:
    import xarray as xr

    with xr.open_dataset(
        path,
        group=group,
        engine="netcdf4",
        mask_and_scale=False,
        decode_times=False,
        decode_timedelta=False,
    ) as ds:
        return ds.load()


def _need(ds: Any, path: Path, group: str, name: str, dims: tuple[str, ...]) -> Any:
    if name not in ds.variables:
        raise FileFormatError(
            f"variable {name!r} is missing", path=str(path), position=f"group {group}"
        )
    var = ds[name]
    if tuple(var.dims) != dims:
        raise FileFormatError(
            f"variable {name!r} has dimensions {tuple(var.dims)}, expected {dims}",
            path=str(path),
            position=f"group {group}",
        )
    return var


def _unpack(var: Any) -> npt.NDArray[np.float64]:
    """Values of a variable as float64, CF-unpacked if it is an integer with a scale.

    Integer data with ``scale_factor`` or ``add_offset`` becomes ``code * scale_factor +
    add_offset``, ``NaN`` where it equals ``_FillValue`` (format 2.0 levels); float data
    (format 1.0, or ``level_encoding="float64"``) is returned as stored.
    """
    raw = np.asarray(var.values)
    attrs = var.attrs
    if raw.dtype.kind not in "iu" or not ({"scale_factor", "add_offset"} & set(attrs)):
        return np.asarray(raw, dtype=np.float64)
    out = raw.astype(np.float64) * float(attrs.get("scale_factor", 1.0)) + float(
        attrs.get("add_offset", 0.0)
    )
    fill = attrs.get("_FillValue", var.encoding.get("_FillValue"))
    if fill is not None:
        out[raw == fill] = np.nan
    return out


def _strings(var: Any) -> tuple[str, ...]:
    return tuple(str(x) for x in np.asarray(var.values).reshape(-1))


def _geometry(ds: Any, path: Path) -> SonarGeometry:
    names = _strings(_need(ds, path, BEAM_GROUP, "beam", ("beam",)))
    n = len(names)

    def beam_values(name: str) -> npt.NDArray[np.float64] | None:
        if name not in ds.variables:
            return None
        return np.asarray(_need(ds, path, BEAM_GROUP, name, ("beam",)).values, dtype=np.float64)

    dx, dy, dz = (beam_values(f"beam_direction_{c}") for c in "xyz")
    az, el = beam_values("beam_azimuth"), beam_values("beam_elevation")
    if az is None or el is None:
        if dx is None or dy is None or dz is None:
            raise FileFormatError(
                "beam directions are missing (need beam_azimuth/beam_elevation "
                "or beam_direction_x/y/z)",
                path=str(path),
                position=BEAM_GROUP,
            )
        az = np.arctan2(dy, dx)
        el = np.arcsin(np.clip(-dz, -1.0, 1.0))
    waz, wel = beam_values("beamwidth_azimuth"), beam_values("beamwidth_elevation")
    if waz is None or wel is None:
        raise FileFormatError(
            "beam widths are missing (beamwidth_azimuth, beamwidth_elevation)",
            path=str(path),
            position=BEAM_GROUP,
        )
    if "beam_fans" in ds.variables:
        fans = [tuple(s) for s in _strings(ds["beam_fans"])]
    else:
        fans = infer_fans(az, el)
    echo_range = np.asarray(_need(ds, path, BEAM_GROUP, "echo_range", ("range_sample",)).values)
    n_bins = int(echo_range.shape[0])
    attrs = ds.attrs
    if "max_range_m" in attrs:
        max_range = float(attrs["max_range_m"])
    elif n_bins > 1:
        max_range = float(echo_range[-1] + 0.5 * (echo_range[-1] - echo_range[-2]))
    else:
        max_range = float(2 * echo_range[0])
    try:
        beams = tuple(
            Beam(names[i], float(az[i]), float(el[i]), float(waz[i]), float(wel[i]), fans[i])  # type: ignore[arg-type]
            for i in range(n)
        )
        return SonarGeometry(
            beams,
            n_bins,
            max_range,
            float(attrs.get("ping_interval_s", 0.1)),
            float(attrs.get("contour_db", 5.0)),
        )
    except FewbeamError as exc:
        raise FileFormatError(
            f"beams do not form a valid sonar geometry: {exc}", path=str(path), position=BEAM_GROUP
        ) from None


def infer_fans(
    az: npt.NDArray[np.float64], el: npt.NDArray[np.float64], tol_rad: float = 1e-9
) -> list[tuple[str, ...]]:
    """Fans of beams from their centres: zero elevation → H, zero azimuth → V, both → HV.

    A beam at zero azimuth and elevation is in both fans only when some other beam is off
    the horizontal plane (a cross); otherwise it is in the horizontal fan.
    """
    flat_el = np.abs(el) <= tol_rad
    flat_az = np.abs(az) <= tol_rad
    has_v = bool((~flat_el).any())
    out: list[tuple[str, ...]] = []
    for h_ok, v_ok in zip(flat_el, flat_az, strict=True):
        if h_ok and v_ok:
            out.append(("H", "V") if has_v else ("H",))
        elif h_ok:
            out.append(("H",))
        else:
            out.append(("V",))
    return out


def read_run_log(path: str | os.PathLike[str]) -> RunLog:
    """Read a NetCDF4 run log written by :func:`write_run_log` (or a compatible producer).

    ``Sonar/Beam_group1`` and ``Platform`` are required; ``Environment``, ``Avoidance``,
    ``Truth`` and ``Provenance`` are optional and read as ``None`` (a missing
    ``Provenance`` becomes one whose ``source`` is the file and whose note says so).

    Raises
    ------
    FileFormatError
        The file is not NetCDF4, a required group or variable is missing, a variable has
        the wrong dimensions, or its data does not decompress; the message names the file,
        the group and what is missing.
    """
    src = Path(path)
    if not src.is_file():
        raise FileFormatError("no such file", path=str(src))
    groups = _groups(src)
    for required in ("Sonar", BEAM_GROUP, "Platform"):
        if required not in groups:
            raise FileFormatError(
                f"required group {required!r} is missing "
                f"(found: {', '.join(sorted(groups)) or 'none'})",
                path=str(src),
                position=f"group {required}",
            )
    try:
        return _read(src, groups)
    except FileFormatError:
        raise
    except FewbeamError as exc:
        raise FileFormatError(f"inconsistent content: {exc}", path=str(src)) from None
    except (KeyError, ValueError, TypeError, OSError, RuntimeError) as exc:
        # RuntimeError: netCDF4's "HDF error", e.g. a compressed chunk that does not inflate.
        raise FileFormatError(f"unreadable content: {exc}", path=str(src)) from None


def _read(src: Path, groups: set[str]) -> RunLog:
    beam = _open(src, BEAM_GROUP)
    geometry = _geometry(beam, src)
    dims3 = ("ping_time", "beam", "range_sample")
    t = np.asarray(_need(beam, src, BEAM_GROUP, "ping_time", ("ping_time",)).values, np.float64)
    level = counts = None
    if "echo_level_db" in beam.variables:
        level = _unpack(_need(beam, src, BEAM_GROUP, "echo_level_db", dims3))
    if "backscatter_counts" in beam.variables:
        var = _need(beam, src, BEAM_GROUP, "backscatter_counts", dims3)
        counts = RawCounts(
            np.asarray(var.values),
            **{
                k: float(var.attrs.get(k, d))
                for k, d in zip(COUNT_ATTRS, (1.0, 0.0, 0.0, 0.0), strict=True)
            },
        )
    if level is None and counts is None:
        raise FileFormatError(
            "neither echo_level_db nor backscatter_counts is present",
            path=str(src),
            position=f"group {BEAM_GROUP}",
        )

    plat = _open(src, "Platform")
    t_nav = np.asarray(_need(plat, src, "Platform", "time1", ("time1",)).values, np.float64)
    nav_kwargs: dict[str, Any] = {}
    for f in NAV_FIELDS:
        var_name = NAV_VARIABLES[f][0]
        if var_name in plat.variables:
            nav_kwargs[f] = np.asarray(_need(plat, src, "Platform", var_name, ("time1",)).values)
    navigation = Navigation(t_nav, **nav_kwargs)

    environment = None
    if "Environment" in groups:
        env = _open(src, "Environment")
        environment = Environment(
            **{
                f: float(env[v[0]].values) if v[0] in env.variables else math.nan
                for f, v in ENV_VARIABLES.items()
            }
        )

    avoidance = _read_avoidance(src) if "Avoidance" in groups else None
    truth = _read_truth(src) if "Truth" in groups else None

    if "Provenance" in groups:
        prov = _open(src, "Provenance")
        seed_text = str(prov.attrs.get("seed", ""))
        provenance = Provenance(
            fewbeam_version=str(prov.attrs.get("fewbeam_version", "")),
            source=str(prov.attrs.get("source", "")),
            created_utc=str(prov.attrs.get("created_utc", "1970-01-01T00:00:00+00:00")),
            configuration_json=str(prov["configuration"].values)
            if "configuration" in prov.variables
            else "{}",
            seed=int(seed_text) if seed_text else None,
            notes=_strings(prov["notes"]) if "notes" in prov.variables else (),
        )
    else:
        provenance = Provenance(
            "", str(src), "1970-01-01T00:00:00+00:00", notes=("the file has no Provenance group",)
        )
    return RunLog(
        geometry,
        t,
        navigation,
        provenance,
        level_db=level,
        counts=counts,
        environment=environment,
        avoidance=avoidance,
        truth=truth,
    )


def _read_avoidance(src: Path) -> Avoidance:
    grp = "Avoidance"
    ds = _open(src, grp)
    names = _strings(_need(ds, src, grp, "action", ("action",)))

    def decode(var_name: str) -> tuple[str, ...]:
        codes = np.asarray(_need(ds, src, grp, var_name, ("ping_time",)).values).astype(np.int64)
        bad = codes[(codes < -1) | (codes >= len(names))]
        if bad.size:
            raise FileFormatError(
                f"{var_name} holds code {int(bad[0])}, not a flag value",
                path=str(src),
                position=f"group {grp}",
            )
        return tuple(NO_ACTION if c < 0 else names[c] for c in codes)

    health = _need(ds, src, grp, "health", ("ping_time",))
    flag_names: tuple[str, ...] = ()
    if "health_flag_names_json" in ds.attrs:
        flag_names = tuple(json.loads(str(ds.attrs["health_flag_names_json"])))
    elif "flag_meanings" in health.attrs:
        flag_names = tuple(str(health.attrs["flag_meanings"]).split())
    return Avoidance(
        action_names=names,
        action=decode("commanded_action"),
        takeover=np.asarray(_need(ds, src, grp, "takeover", ("ping_time",)).values) != 0,
        best_action=decode("best_action"),
        collision_probability=_need(
            ds, src, grp, "collision_probability", ("ping_time", "action")
        ).values,
        expected_loss=_need(ds, src, grp, "expected_loss", ("ping_time", "action")).values,
        health=np.asarray(health.values),
        health_flag_names=flag_names,
        settings_json=str(ds.attrs.get("settings", "{}")),
    )


def _read_truth(src: Path) -> Truth:
    grp = "Truth"
    ds = _open(src, grp)
    return Truth(
        target_names=_strings(_need(ds, src, grp, "target", ("target",))),
        target_kinds=_strings(_need(ds, src, grp, "target_kind", ("target",))),
        target_position_ned_m=_need(
            ds, src, grp, "target_position", ("ping_time", "target", "ned")
        ).values,
        clearance_m=_need(ds, src, grp, "clearance", ("ping_time",)).values,
        target_clearance_m=_need(ds, src, grp, "target_clearance", ("ping_time", "target")).values,
    )
