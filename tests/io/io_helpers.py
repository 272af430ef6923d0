"""Comparison helpers for run logs, and a writer of the older (1.0) layout."""

from __future__ import annotations

from pathlib import Path

import netCDF4
import numpy as np

from fewbeam.io import RunLog, write_run_log

NAV_EXACT = (
    "t_s",
    "north_m",
    "east_m",
    "depth_m",
    "speed_mps",
    "sway_mps",
    "heave_mps",
    "yaw_rate_rps",
    "pitch_rate_rps",
    "altitude_m",
)
NAV_ATTITUDE = ("roll_rad", "pitch_rad", "heading_rad")


def assert_same_array(a: object, b: object) -> None:
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype, (a.dtype, b.dtype)
    assert a.shape == b.shape
    assert a.tobytes() == b.tobytes()  # bit for bit (NaN payloads included)


def assert_logs_identical(a: RunLog, b: RunLog) -> None:
    """Every field equal, arrays bit for bit."""
    assert a.geometry == b.geometry
    assert_same_array(a.ping_time_s, b.ping_time_s)
    assert (a.level_db is None) == (b.level_db is None)
    if a.level_db is not None:
        assert_same_array(a.level_db, b.level_db)
    assert (a.counts is None) == (b.counts is None)
    if a.counts is not None and b.counts is not None:
        assert_same_array(a.counts.counts, b.counts.counts)
        for k in ("scale_db_per_count", "offset_db", "tvg_spreading_db", "tvg_absorption_db_per_m"):
            assert getattr(a.counts, k) == getattr(b.counts, k)
    for name in (*NAV_EXACT, *NAV_ATTITUDE):
        assert_same_array(a.navigation.column(name), b.navigation.column(name))
    assert a.environment == b.environment
    assert a.provenance == b.provenance
    assert (a.avoidance is None) == (b.avoidance is None)
    if a.avoidance is not None and b.avoidance is not None:
        assert_avoidance_equal(a, b)
    assert (a.truth is None) == (b.truth is None)
    if a.truth is not None and b.truth is not None:
        assert a.truth.target_names == b.truth.target_names
        assert a.truth.target_kinds == b.truth.target_kinds
        for k in ("target_position_ned_m", "clearance_m", "target_clearance_m"):
            assert_same_array(getattr(a.truth, k), getattr(b.truth, k))


def assert_avoidance_equal(a: RunLog, b: RunLog) -> None:
    x, y = a.avoidance, b.avoidance
    assert x is not None
    assert y is not None
    assert x.action_names == y.action_names
    assert x.action == y.action
    assert x.best_action == y.best_action
    assert_same_array(x.takeover, y.takeover)
    assert_same_array(x.collision_probability, y.collision_probability)
    assert_same_array(x.expected_loss, y.expected_loss)
    assert_same_array(x.health, y.health)
    assert x.health_flag_names == y.health_flag_names
    assert x.settings_json == y.settings_json


def write_format_1_0(path: Path, log: RunLog) -> Path:
    """``log`` as fewbeam wrote it in layout 1.0: float64 levels, no compression, contiguous
    variables, fixed dimensions, ``fewbeam_run_log_version = "1.0"``.

    Built by copying a float64 log variable by variable with netCDF4, so that it does not
    depend on the current writer's encoding of anything but the values.
    """
    lossless = write_run_log(path.with_name(f"lossless-{path.name}"), log, level_encoding="float64")

    def copy(src: netCDF4.Group, dst: netCDF4.Group) -> None:
        for name, dim in src.dimensions.items():
            dst.createDimension(name, len(dim))
        for name, var in src.variables.items():
            var.set_auto_maskandscale(False)
            attrs = {k: var.getncattr(k) for k in var.ncattrs()}
            fill = attrs.pop("_FillValue", None)
            out = dst.createVariable(
                name, var.datatype, var.dimensions, fill_value=fill, contiguous=bool(var.ndim)
            )
            out.set_auto_maskandscale(False)
            out.setncatts(attrs)
            out[...] = var[...]
        dst.setncatts({k: src.getncattr(k) for k in src.ncattrs()})
        for name, grp in src.groups.items():
            copy(grp, dst.createGroup(name))

    with netCDF4.Dataset(lossless) as src, netCDF4.Dataset(path, "w", format="NETCDF4") as dst:
        copy(src, dst)
        dst.setncattr("fewbeam_run_log_version", "1.0")
    lossless.unlink()
    return path
