"""tsjax: a differentiable simulator of the petrographic polarising microscope, in JAX.

Units at the public surface: wavelengths in nm, thicknesses in µm, angles in degrees.
"""

from . import data
from ._accessory import ACCESSORIES, Accessory, QuartzWedge, RetarderPlate
from ._cache import _enable_compilation_cache_on_import, enable_compilation_cache
from ._colour import (
    SPECTRAL_RANGE_NM,
    spectrum_to_xyz,
    srgb_decode,
    srgb_encode,
    white_xyz,
    xyz_to_lab,
    xyz_to_linear_srgb,
    xyz_to_srgb,
)
from ._dispersion import Cauchy, Constant, Dispersion, InversePole, Sellmeier
from ._interference_map import IntensityMap, InterferenceMap, PaperMap
from ._jones import Paths, apply_modifier, coherency_matrix, linear_polarizer
from ._material import IsotropicMaterial, UniaxialMaterial
from ._michel_levy import michel_levy, michel_levy_xyz, plot_michel_levy
from ._microscope import Microscope, wave_transmittance
from ._minerals import mineral, minerals
from ._mounting import Mounting
from ._plate import jones_matrix, plane_wave_transmittance
from ._render import Image, ValidRangeWarning, render
from ._sampler import MonteCarlo, Quadrature, Sampler
from ._specimen import GrainSection, Local, Plate, Specimen, Wedge, voronoi_section

__all__ = [
    "data",
    "ACCESSORIES",
    "Accessory",
    "RetarderPlate",
    "QuartzWedge",
    "SPECTRAL_RANGE_NM",
    "spectrum_to_xyz",
    "srgb_encode",
    "srgb_decode",
    "white_xyz",
    "xyz_to_lab",
    "xyz_to_linear_srgb",
    "xyz_to_srgb",
    "Cauchy",
    "Constant",
    "Dispersion",
    "InversePole",
    "Sellmeier",
    "IntensityMap",
    "InterferenceMap",
    "PaperMap",
    "Paths",
    "apply_modifier",
    "coherency_matrix",
    "linear_polarizer",
    "IsotropicMaterial",
    "UniaxialMaterial",
    "michel_levy",
    "michel_levy_xyz",
    "plot_michel_levy",
    "Microscope",
    "wave_transmittance",
    "Mounting",
    "mineral",
    "minerals",
    "Plate",
    "Specimen",
    "Local",
    "Wedge",
    "GrainSection",
    "voronoi_section",
    "jones_matrix",
    "plane_wave_transmittance",
    "Image",
    "render",
    "ValidRangeWarning",
    "enable_compilation_cache",
    "MonteCarlo",
    "Quadrature",
    "Sampler",
]

# JAX's persistent compilation cache, unless the user set or refused one (see there)
_enable_compilation_cache_on_import()
