"""fitting: the inverse layer of tsjax — from micrographs to the optic-axis orientation,
the retardation, thickness or birefringence, and the likely mineral.

It uses `tsjax`'s public names and its semi-public tier `tsjax.internal`; `tsjax` never
names it. Its commands (``tsjax fit``, ``tsjax identify``, ``tsjax map``) plug into the
``tsjax`` command line through the ``tsjax.commands`` entry points. The names below are
loaded on first use (PEP 562): ``import fitting`` alone imports no JAX.

- `load_image`, `load_stack`: PNG, JPEG, TIFF or arrays → linear RGB; `degrade`: a
  synthetic camera for test targets.
- `fit_conoscopic`: one interference figure → tilt, azimuth, thickness (or d·|Δn| and a
  mean index), the photograph's aperture, polariser frame, blur and colour response, and
  the optic sign with an accessory plate.
- `fit_orthoscopic`: one grain at several stage angles, with and without a plate →
  retardation, slow direction, c-axis azimuth and tilt where material and thickness allow.
- `FitResult`: values in API units, standard errors, the fitted image, residual, status,
  the runner-up basins.
- `identify`, `Evidence`, `Identification`: a posterior over the minerals of
  `tsjax.data.MINERALS` from fits or explicit values.
- `fit_orthoscopic_map`: a whole section from a stack (stage or polars turned, the plate,
  oblique beams) → an `OrientationMap` of per-pixel c-axes, `Grains` after
  `OrientationMap.segment`; the fabric: `orientation_tensor` (`Fabric`), pole figures
  (`plot_pole_figure`), CIP-style c-axis maps (`plot_c_axis_map`, `c_axis_colours`) and
  the stereonet convention (`trend_plunge`, `c_axis_from_trend_plunge`).

The private modules behind these names are grouped by concept in sub-packages, whose own
``__init__`` imports nothing: `fitting.core` (parameters, the engine, quality, results,
image input), `fitting.conoscopic`, `fitting.orthoscopic`, `fitting.map`, `fitting.fabric`
(statistics apart from the plots), `fitting.identification` and `fitting.cli` (the
commands).
"""

from tsjax.internal import lazy_names as _lazy_names

# each public name and the module that defines it
_SUBMODULES = {
    ".conoscopic._fit": ("fit_conoscopic",),
    ".core._degrade": ("degrade",),
    ".fabric._plot": ("c_axis_colours", "plot_c_axis_map", "plot_pole_figure"),
    ".fabric._statistics": ("Fabric", "c_axis_from_trend_plunge", "orientation_tensor",
                            "trend_plunge"),
    ".identification._evidence": ("Evidence",),
    ".identification._identify": ("Identification", "identify"),
    ".core._image": ("load_image", "load_stack"),
    ".map._fit": ("fit_orthoscopic_map",),
    ".map._results": ("Grains", "OrientationMap"),
    ".orthoscopic._fit": ("fit_orthoscopic",),
    ".core._result": ("FitResult",),
}
_LAZY = {name: module for module, names in _SUBMODULES.items() for name in names}

__all__ = [
    "fit_conoscopic",
    "fit_orthoscopic",
    "FitResult",
    "degrade",
    "load_image",
    "load_stack",
    "identify",
    "Evidence",
    "Identification",
    "fit_orthoscopic_map",
    "OrientationMap",
    "Grains",
    "Fabric",
    "orientation_tensor",
    "plot_pole_figure",
    "plot_c_axis_map",
    "c_axis_colours",
    "trend_plunge",
    "c_axis_from_trend_plunge",
]

__getattr__, __dir__ = _lazy_names(__name__, _LAZY)
