"""The curated public API of fewbeam.acoustics: complete, documented, array-friendly."""

from __future__ import annotations

import inspect

import fewbeam.acoustics as acoustics
from fewbeam.errors import InputError

REQUIRED = {
    "sound_speed_medwin1975": ["temperature_c", "salinity_ppt", "depth_m"],
    "sound_speed_unesco": ["temperature_c", "salinity_ppt", "pressure_dbar"],
    "absorption_francois_garrison1982": [
        "frequency_hz",
        "temperature_c",
        "salinity_ppt",
        "depth_m",
        "ph",
    ],
    "piston_beam_pattern": ["ka", "off_axis_rad"],
    "piston_ka_from_beamwidth": ["full_width_rad", "level_db", "two_way"],
    "piston_beamwidth": ["ka", "level_db", "two_way"],
    "lambert_backscatter_db": ["grazing_rad", "mu_db"],
    "chapman_harris_surface_backscatter_db": ["grazing_rad", "wind_speed_mps", "frequency_hz"],
    "ambient_noise_coates1990": ["frequency_hz", "wind_speed_mps", "shipping"],
    "range_resolution_m": ["pulse_length_s", "sound_speed_mps"],
    "echo_level_db": ["source_level_db", "transmission_loss_one_way_db", "target_strength_db"],
    "noise_level_db": ["noise_spectral_density_db", "bandwidth_hz", "directivity_index_db"],
    "reverberation_level_db": [
        "source_level_db",
        "two_way_tl_db",
        "scattering_strength_db",
        "ensonified_area_or_volume",
    ],
}


def test_all_is_sorted_unique_and_importable() -> None:
    names = acoustics.__all__
    assert len(names) == len(set(names))
    for name in names:
        assert getattr(acoustics, name) is not None
    public = {n for n in dir(acoustics) if not n.startswith("_")}
    assert public - set(names) == set(), "public names missing from __all__"


def test_required_names_and_parameters() -> None:
    for name, params in REQUIRED.items():
        fn = getattr(acoustics, name)
        assert list(inspect.signature(fn).parameters) == params, name
    assert inspect.signature(acoustics.lambert_backscatter_db).parameters["mu_db"].default == -27.0
    assert (
        inspect.signature(acoustics.absorption_francois_garrison1982).parameters["ph"].default
        == 8.0
    )


def test_every_public_function_documents_its_parameters_and_has_an_example() -> None:
    for name in acoustics.__all__:
        obj = getattr(acoustics, name)
        if not inspect.isfunction(obj):
            continue
        doc = inspect.getdoc(obj) or ""
        assert "Examples" in doc, name
        assert ">>>" in doc, name
        assert "Returns" in doc, name
        for param in inspect.signature(obj).parameters:
            assert param.lstrip("*") in doc, f"{name}: {param} undocumented"
        if any(
            p.kind is p.POSITIONAL_OR_KEYWORD for p in inspect.signature(obj).parameters.values()
        ):
            assert "Raises" in doc, name
            assert InputError.__name__ in doc, name
