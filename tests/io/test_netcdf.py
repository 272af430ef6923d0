"""NetCDF4 run logs: exact round trips, optional groups, malformed files."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr
from io_fixtures import make_log
from io_helpers import assert_logs_identical

from fewbeam.errors import FileFormatError
from fewbeam.io import read_run_log, write_run_log

pytestmark = pytest.mark.tools


@pytest.mark.parametrize("counts", [False, True])
def test_round_trip_exact(tmp_path: Path, counts: bool) -> None:
    log = make_log(counts=counts)
    path = write_run_log(tmp_path / "run.nc", log)
    assert_logs_identical(read_run_log(path), log)


def test_round_trip_counts_only(tmp_path: Path) -> None:
    log = dataclasses.replace(make_log(counts=True), level_db=None)
    back = read_run_log(write_run_log(tmp_path / "run.nc", log))
    assert back.level_db is None
    assert_logs_identical(back, log)


def test_write_is_atomic_and_replaces(tmp_path: Path) -> None:
    path = tmp_path / "run.nc"
    path.write_text("old")
    write_run_log(path, make_log())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.nc"]
    assert read_run_log(path).n_pings == 20


def test_failed_write_leaves_nothing(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match="cannot write run log"):
        write_run_log(tmp_path / "missing-dir" / "run.nc", make_log())
    assert list(tmp_path.iterdir()) == []


def test_crash_mid_write_keeps_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = write_run_log(tmp_path / "run.nc", make_log(seed=1))
    before = path.read_bytes()
    calls = {"n": 0}
    real = xr.Dataset.to_netcdf

    def failing(self: xr.Dataset, *args: object, **kwargs: object) -> object:
        calls["n"] += 1
        if calls["n"] == 4:
            raise OSError("disk full")
        return real(self, *args, **kwargs)  # type: ignore[call-overload]

    monkeypatch.setattr(xr.Dataset, "to_netcdf", failing)
    with pytest.raises(FileFormatError, match="disk full"):
        write_run_log(path, make_log(seed=2))
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.nc"]


def test_cf_attributes(tmp_path: Path) -> None:
    path = write_run_log(tmp_path / "run.nc", make_log())
    with xr.open_dataset(path, group="Sonar/Beam_group1") as ds:
        assert ds["echo_level_db"].dims == ("ping_time", "beam", "range_sample")
        assert ds["echo_range"].attrs["units"] == "m"
        assert list(ds["beam"].values[:3]) == ["H-2", "H-1", "C"]
        assert ds["beam_direction_x"].values[2] == 1.0
    with xr.open_dataset(path, group="Avoidance", mask_and_scale=False) as ds:
        assert ds["commanded_action"].attrs["flag_meanings"] == "straight left right up down"
        assert ds["health"].attrs["flag_meanings"] == "no_navigation map_saturated late_ping"
        assert ds["health"].attrs["flag_masks"].tolist() == [1, 2, 4]
    with xr.open_dataset(path, group="Platform") as ds:
        assert ds["depth"].attrs["standard_name"] == "depth"
        assert ds["time1"].dims == ("time1",)


def test_missing_optional_groups_read_as_none(tmp_path: Path) -> None:
    path = write_run_log(tmp_path / "run.nc", make_log(optional=False))
    # and a producer that writes no Provenance group either
    src = netCDF4.Dataset(path)
    out = netCDF4.Dataset(tmp_path / "foreign.nc", "w")
    for name in ("Sonar",):
        grp = out.createGroup(name)
        sub = grp.createGroup("Beam_group1")
        b = src["Sonar/Beam_group1"]
        for d, dim in b.dimensions.items():
            sub.createDimension(d, len(dim))
        for vname, var in b.variables.items():
            v = sub.createVariable(vname, var.datatype, var.dimensions)
            v.setncatts({k: var.getncattr(k) for k in var.ncattrs() if k != "_FillValue"})
            v[...] = var[...]
        sub.setncatts({k: b.getncattr(k) for k in b.ncattrs()})
    p = src["Platform"]
    grp = out.createGroup("Platform")
    grp.createDimension("time1", len(p.dimensions["time1"]))
    for vname in ("time1", "speed", "depth"):
        v = grp.createVariable(vname, "f8", ("time1",))
        v[...] = p[vname][...]
    out.close()
    src.close()
    log = read_run_log(tmp_path / "foreign.nc")
    assert log.environment is None
    assert log.avoidance is None
    assert log.truth is None
    assert "no Provenance group" in log.provenance.notes[0]
    assert np.isnan(log.navigation.heading_rad).all()
    assert not np.isnan(log.navigation.speed_mps).any()


def test_not_netcdf(tmp_path: Path) -> None:
    bad = tmp_path / "junk.nc"
    bad.write_bytes(b"hello, not a NetCDF file")
    with pytest.raises(FileFormatError, match=r"junk.nc: not a NetCDF4 file"):
        read_run_log(bad)


def test_missing_beam_group(tmp_path: Path) -> None:
    path = tmp_path / "nobeam.nc"
    with netCDF4.Dataset(path, "w") as nc:
        nc.createGroup("Platform")
    with pytest.raises(FileFormatError, match=r"nobeam.nc at group Sonar: required group 'Sonar'"):
        read_run_log(path)


def test_missing_platform_group(tmp_path: Path) -> None:
    path = tmp_path / "noplat.nc"
    with netCDF4.Dataset(path, "w") as nc:
        nc.createGroup("Sonar").createGroup("Beam_group1")
    with pytest.raises(FileFormatError, match=r"noplat.nc at group Platform: required group"):
        read_run_log(path)


def test_wrong_dims(tmp_path: Path) -> None:
    path = write_run_log(tmp_path / "run.nc", make_log())
    with netCDF4.Dataset(path, "a") as nc:
        grp = nc["Sonar/Beam_group1"]
        grp.renameVariable("echo_level_db", "old")
        v = grp.createVariable("echo_level_db", "f8", ("beam", "ping_time", "range_sample"))
        v[...] = 0.0
    with pytest.raises(
        FileFormatError,
        match=r"run.nc at group Sonar/Beam_group1: variable "
        r"'echo_level_db' has dimensions \('beam', 'ping_time', 'range_sample'\)",
    ):
        read_run_log(path)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match="no such file"):
        read_run_log(tmp_path / "nope.nc")
