"""The scene: what is looked at and the instrument that looks.

- `_specimen`: the specimens (`tsjax.Plate`, `Wedge`, `GrainSection`, `voronoi_section`)
  and the `tsjax.Specimen` interface a specimen of one's own implements;
- `_mounting`: the glass slide, mounting medium and cover slip around the section;
- `_accessory`: the compensators (gypsum and mica plates, the quartz wedge);
- `_microscope`: `tsjax.Microscope` (polariser, stage, analyser, orthoscopic or
  conoscopic), the tracers that take one ray through it, and `wave_transmittance`.

The public names are `tsjax`'s; this package imports nothing, so that ``import tsjax``
stays light.
"""
