"""`fit_orthoscopic`: one grain at several stage angles (this ``__init__`` imports
nothing).

- `_model`: the grain's forward model: crystal, lamp, plate, the reported values;
- `_fit`: `fit_orthoscopic`: the stage harmonic, the starts, the camera choice.
"""
