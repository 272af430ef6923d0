"""Underwater acoustics: pure, vectorised physics functions for the sonar model.

Sound speed, absorption, spreading and transmission loss, beam patterns, scattering
strengths, target strengths, ambient noise and the active sonar equation. Every function
takes scalars or arrays that broadcast like numpy and returns a float (numpy float64) for
scalar inputs or an ndarray otherwise. Inputs are validated at the call: non-finite values
and values out of the documented range raise :class:`fewbeam.errors.InputError`.

Conventions: SI units (Hz, m, s, rad, m/s, °C, ppt, dbar); absorption in dB/km; levels in
dB re 1 µPa (source levels at 1 m); noise spectral densities in dB re 1 µPa²/Hz; target
strengths in dB re 1 m²; scattering strengths in dB re 1 m²/m² (boundaries) or 1 m²/m³
(volume); beam patterns as linear one-way intensity factors (the two-way factor is the
square). See ``docs/acoustics.md`` for each model's equation, validity and reference.

>>> from fewbeam.acoustics import piston_ka_from_beamwidth, piston_beamwidth
>>> ka = piston_ka_from_beamwidth(0.1745, 5.0, two_way=True)
>>> round(float(piston_beamwidth(ka, 5.0, two_way=True)), 4)
0.1745
"""

from fewbeam.acoustics._absorption import (
    FrancoisGarrisonTerms,
    absorption_ainslie_mccolm1998,
    absorption_francois_garrison1982,
    absorption_francois_garrison1982_terms,
)
from fewbeam.acoustics._beam_pattern import (
    equivalent_two_way_beam_angle_sr,
    equivalent_two_way_beam_width_rad,
    piston_beam_pattern,
    piston_beamwidth,
    piston_directivity_index_db,
    piston_ka_from_beamwidth,
    rectangular_beam_pattern,
    rectangular_beamwidth,
    rectangular_directivity_index_db,
    rectangular_length_from_beamwidth,
)
from fewbeam.acoustics._noise import (
    AmbientNoiseTerms,
    ambient_noise_coates1990,
    ambient_noise_coates1990_terms,
    noise_level_in_band_db,
    thermal_noise_db,
)
from fewbeam.acoustics._propagation import (
    pulse_length_for_bin_s,
    range_resolution_m,
    spherical_spreading_loss_db,
    transmission_loss_db,
    two_way_transmission_loss_db,
    wavelength_m,
    wavenumber_rad_per_m,
)
from fewbeam.acoustics._scattering import (
    VOLUME_BACKSCATTER_CLEAR_LAKE_DB,
    chapman_harris_surface_backscatter_db,
    lambert_backscatter_db,
    volume_backscatter_db,
)
from fewbeam.acoustics._sonar_equation import (
    combine_levels_db,
    echo_level_db,
    ensonified_area_m2,
    ensonified_volume_m3,
    noise_level_db,
    reverberation_level_db,
    signal_excess_db,
)
from fewbeam.acoustics._sound_speed import (
    pressure_dbar_from_depth,
    sound_speed_medwin1975,
    sound_speed_unesco,
)
from fewbeam.acoustics._target_strength import (
    cylinder_broadside_target_strength_db,
    cylinder_target_strength_db,
    sphere_target_strength_db,
)

__all__ = [
    "VOLUME_BACKSCATTER_CLEAR_LAKE_DB",
    "AmbientNoiseTerms",
    "FrancoisGarrisonTerms",
    "absorption_ainslie_mccolm1998",
    "absorption_francois_garrison1982",
    "absorption_francois_garrison1982_terms",
    "ambient_noise_coates1990",
    "ambient_noise_coates1990_terms",
    "chapman_harris_surface_backscatter_db",
    "combine_levels_db",
    "cylinder_broadside_target_strength_db",
    "cylinder_target_strength_db",
    "echo_level_db",
    "ensonified_area_m2",
    "ensonified_volume_m3",
    "equivalent_two_way_beam_angle_sr",
    "equivalent_two_way_beam_width_rad",
    "lambert_backscatter_db",
    "noise_level_db",
    "noise_level_in_band_db",
    "piston_beam_pattern",
    "piston_beamwidth",
    "piston_directivity_index_db",
    "piston_ka_from_beamwidth",
    "pressure_dbar_from_depth",
    "pulse_length_for_bin_s",
    "range_resolution_m",
    "rectangular_beam_pattern",
    "rectangular_beamwidth",
    "rectangular_directivity_index_db",
    "rectangular_length_from_beamwidth",
    "reverberation_level_db",
    "signal_excess_db",
    "sound_speed_medwin1975",
    "sound_speed_unesco",
    "sphere_target_strength_db",
    "spherical_spreading_loss_db",
    "thermal_noise_db",
    "transmission_loss_db",
    "two_way_transmission_loss_db",
    "volume_backscatter_db",
    "wavelength_m",
    "wavenumber_rad_per_m",
]
