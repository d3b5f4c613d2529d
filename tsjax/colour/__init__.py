"""Colour: from a transmittance spectrum to what the eye or a camera sees.

- `_cie`: the CIE tables (colour matching functions and illuminants, from colour-science,
  stored beside the compilation cache), spectrum → XYZ, sRGB and CIELAB;
- `_michel_levy`: the Michel-Lévy interference colours and chart.

The public names are `tsjax`'s (``tsjax.xyz_to_srgb``, ``tsjax.michel_levy``, …); the
tables' semi-public helpers are in `tsjax.internal`. This package imports nothing (not
colour-science either, which `_cie` loads), so that ``import tsjax`` stays light.
"""
