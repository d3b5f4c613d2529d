"""`fit_conoscopic`: one interference figure (this ``__init__`` imports nothing).

- `_model`: the figure's forward model: pupil, blur, the scope, the reported values;
- `_fit`: `fit_conoscopic`, its stages from the detected geometry to the fine grid;
- `_detect`: the aperture's rim (whole, clipped, none), the isogyre cross, the rings'
  centre;
- `_working`: the fixed working grids: area averages, windows, the ring density.
"""
