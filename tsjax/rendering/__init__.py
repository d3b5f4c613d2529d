"""Rendering: how an image is computed from a microscope.

- `_render`: `tsjax.render`, which traces rays through the microscope in batches of
  compiled programs, and `ValidRangeWarning`;
- `_image`: the `tsjax.Image` it returns (spectrum, colours, their standard errors);
- `_sampler`: how rays are chosen (`MonteCarlo`, `Quadrature`);
- `_random`: the counter-based random numbers of the Monte Carlo sampler;
- `_interference_map`: where the rays' light is collected before it becomes an image
  (`IntensityMap`, `PaperMap`).

Named ``rendering`` so that ``tsjax.render`` stays the function. The public names are
`tsjax`'s; this package imports nothing, so that ``import tsjax`` stays light.
"""
