"""Materials: dispersion formulas (`_dispersion`), the uniaxial and isotropic materials
built from them (`_material`), and the look-up of the minerals in `tsjax.data`
(`_catalogue`: `tsjax.mineral`, `tsjax.minerals`).

The public names are `tsjax`'s (``tsjax.UniaxialMaterial``, ``tsjax.mineral``, …); this
package imports nothing, so that ``import tsjax`` stays light.
"""
