"""tsjax: a differentiable simulator of the petrographic polarising microscope, in JAX.

Units at the public surface: wavelengths in nm, thicknesses in µm, angles in degrees.

The names below are loaded on first use (PEP 562, as SciPy and scikit-image load
lazily): ``import tsjax`` alone imports neither JAX nor the physics, so that the
``tsjax`` command answers ``--help`` at once. `tsjax.internal` is the semi-public tier
for downstream libraries (no stability promise).

The private modules behind these names are grouped by concept in subpackages, whose
own ``__init__`` imports nothing: `tsjax.optics` (the plane-wave physics of the
slab), `tsjax.materials` (dispersion, materials, the mineral catalogue over
`tsjax.data`), `tsjax.scene` (specimens, mounting, accessories, the microscope),
`tsjax.rendering` (`render`, the samplers, the interference maps, `Image`),
`tsjax.colour` (the CIE tables, Michel-Lévy) and `tsjax.cli` (the ``tsjax`` command).
"""

import sys as _sys

from ._lazy import lazy_names as _lazy_names

# each public name and the module that defines it
_SUBMODULES = {
    ".scene._accessory": ("ACCESSORIES", "Accessory", "QuartzWedge", "RetarderPlate"),
    ".colour._cie": ("SPECTRAL_RANGE_NM", "spectrum_to_xyz", "srgb_decode", "srgb_encode",
                     "white_xyz", "xyz_to_lab", "xyz_to_linear_srgb", "xyz_to_srgb"),
    ".materials._dispersion": ("AbsorptionBands", "Cauchy", "Constant", "Dispersion", "Drude",
                               "InversePole", "Sellmeier"),
    ".rendering._interference_map": ("IntensityMap", "InterferenceMap", "PaperMap"),
    ".optics._jones": ("Paths", "apply_modifier", "coherency_matrix", "linear_polarizer"),
    ".materials._material": ("BiaxialMaterial", "IsotropicMaterial", "UniaxialMaterial"),
    ".colour._michel_levy": ("michel_levy", "michel_levy_xyz", "plot_michel_levy"),
    ".scene._microscope": ("Microscope", "wave_paths", "wave_transmittance"),
    ".materials._catalogue": ("biaxial_mineral", "biaxial_minerals", "mineral", "minerals",
                              "olivine", "orthopyroxene", "plagioclase"),
    ".scene._mounting": ("Mounting",),
    ".scene._extinction": ("Extinction", "extinction"),
    ".optics._slab": ("jones_matrix", "plane_wave_transmittance"),
    ".rendering._image": ("Image",),
    ".rendering._render": ("ValidRangeWarning", "render"),
    "._cache": ("enable_compilation_cache",),
    ".rendering._sampler": ("MonteCarlo", "Quadrature", "Sampler"),
    ".scene._specimen": ("BiaxialLocal", "GrainSection", "Local", "Plate", "Specimen", "Wedge",
                         "voronoi_section"),
}
_LAZY = {name: module for module, names in _SUBMODULES.items() for name in names}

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
    "Drude",
    "AbsorptionBands",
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
    "BiaxialMaterial",
    "IsotropicMaterial",
    "UniaxialMaterial",
    "michel_levy",
    "michel_levy_xyz",
    "plot_michel_levy",
    "Microscope",
    "wave_transmittance",
    "wave_paths",
    "Mounting",
    "Extinction",
    "extinction",
    "mineral",
    "minerals",
    "biaxial_mineral",
    "biaxial_minerals",
    "olivine",
    "plagioclase",
    "orthopyroxene",
    "Plate",
    "Specimen",
    "Local",
    "BiaxialLocal",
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

_cache_checked = False


def _first_use():
    """JAX's persistent compilation cache, unless the user set or refused one (see
    `enable_compilation_cache`): once, before tsjax's physics is first loaded."""
    global _cache_checked
    if not _cache_checked:
        _cache_checked = True
        from ._cache import _enable_compilation_cache_on_import

        _enable_compilation_cache_on_import()


__getattr__, __dir__ = _lazy_names(__name__, {**_LAZY, "data": (".data", None)},
                                   before=_first_use)


if "jax" in _sys.modules:  # JAX is loaded already: the cache is set up now, as it was
    _first_use()
