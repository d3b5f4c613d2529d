"""The fabric of c-axes (this ``__init__`` imports nothing).

- `_statistics`: trend and plunge, the orientation tensor (`Fabric`), the checks of axes
  and weights, and the conventions every function here follows;
- `_plot`: the CIP-style colour look-up, the c-axis map and its legend, the pole figure
  (matplotlib and mplstereonet, imported when a plot is drawn), as orix keeps ``plot/``.
"""
