"""Optics: the plane-wave physics of a uniaxial slab, as pure functions.

- `_modes`: the modes (k_z and fields) of isotropic and uniaxial media;
- `_faces`: transmission and reflection of those modes across a planar face;
- `_jones`: polarisation algebra (Jones vectors, coherency matrices, polarisers);
- `_slab`: a uniaxial slab between two isotropic media, its Jones matrix split into the
  o and e paths, and the public plane-wave transmittance of a `tsjax.Plate`;
- `_oblique`: the slab's pupil fields for any wave direction in closed form
  (conoscopy's ray kernel).

The public names are `tsjax`'s (``tsjax.jones_matrix``, ``tsjax.linear_polarizer``, …);
this package imports nothing, so that ``import tsjax`` stays light.
"""
