"""`fit_orthoscopic_map`: the c-axis of every pixel of a section, and its grains (this
``__init__`` imports nothing). The method is `fitting.map._fit`'s docstring.

- `_input`: the stack as one array, registered to the stage-0 frame;
- `_physics`: one target's physics (a pixel or a grain's mean colours) through tsjax,
  the residual, the colour curve at 45° the orders are read from;
- `_solve`: one target's fit: the extinction in closed form, the order, the slow/fast and
  dip choices, damped Gauss–Newton (and why it is not the engine's);
- `_tiles`: that fit vmapped, compiled once per stack setup, over host tiles sharded over
  the JAX devices;
- `_gains`: the camera common to the stack (gains, background, vignetting);
- `_results`: `OrientationMap`, `Grains`, the values and errors derived, CSV tables;
- `_segment`: `OrientationMap.segment`: misorientation, region merging, the grains' fits;
- `_fit`: `fit_orthoscopic_map`, the entry point.
"""
