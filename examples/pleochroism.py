"""Absorption and pleochroism: coloured minerals in plane-polarised light.

    python examples/pleochroism.py [--output docs/pleochroism.png] [--rays N]

Top row: a granite-like section of quartz, biotite and green hornblende, 30 µm, in
plane-polarised light (``analyzer_deg=None``, the polariser east–west) with the stage at
0°, 45° and 90°, and between crossed polars. Quartz is colourless; each biotite and
hornblende grain changes its colour as the stage turns (biotite from pale yellow to dark
brown, hornblende from pale yellow-green to dark green: `tsjax.data.absorption`), and the
grains' colours differ with their orientation. Bottom row: a schorl prism (c along the
polariser, then across it: O > E) and a glaucophane plate cut normal to its acute
bisectrix X in converging light, with the analyser out (its body colours change across
the figure with the vibration directions of each wave, violet towards the diagonals
where the light divides between the lavender Y and the blue Z vibrations) and between
crossed polars (the isogyres and rings, tinted by the absorption).
"""

from __future__ import annotations

import argparse
import warnings

import jax
from _figures import Figure, panel, save

import tsjax


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default="docs/pleochroism.png")
    parser.add_argument("--rays", type=int, default=2**22)
    args = parser.parse_args()
    # the catalogue's minerals have no dispersion data: the warning says so for each
    warnings.filterwarnings("ignore", category=tsjax.ValidRangeWarning)
    rock = tsjax.voronoi_section(
        [tsjax.mineral("quartz"), tsjax.biaxial_mineral("biotite", absorbing=True),
         tsjax.biaxial_mineral("hornblende", absorbing=True)],
        40, 2000.0, jax.random.key(3), fractions=(0.4, 0.35, 0.25))
    schorl = tsjax.mineral("schorl", absorbing=True)
    fig = Figure(figsize=(9.6, 5.2), dpi=110)
    top = [(f"PPL, stage {s:g}°", s, None) for s in (0.0, 45.0, 90.0)]
    top.append(("crossed polars, stage 0°", 0.0, 90.0))
    for i, (title, stage, analyzer) in enumerate(top):
        scope = tsjax.Microscope(rock, stage_deg=stage, analyzer_deg=analyzer,
                                 field_of_view_um=2000.0)
        img = tsjax.render(scope, shape=(200, 200), n_rays=args.rays, key=jax.random.key(i))
        panel(fig.add_subplot(2, 4, i + 1), img, title)
    glaucophane = tsjax.Plate(tsjax.biaxial_mineral("glaucophane", absorbing=True), 150.0,
                              orientation=[[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    bottom = [("schorl prism, c along\nthe polariser (E)", tsjax.Plate(schorl, 30.0, 90.0, 0.0),
               "orthoscopic", None),
              ("schorl prism, c across\nthe polariser (O)", tsjax.Plate(schorl, 30.0, 90.0, 90.0),
               "orthoscopic", None),
              ("glaucophane ⊥ X, 150 µm,\nconverging light, PPL", glaucophane, "conoscopic",
               None),
              ("the same, crossed polars", glaucophane, "conoscopic", 90.0)]
    for i, (title, plate, mode, analyzer) in enumerate(bottom):
        scope = tsjax.Microscope(plate, mode=mode, analyzer_deg=analyzer, na=0.85)
        img = tsjax.render(scope, shape=(160, 160), n_rays=args.rays // 2,
                           key=jax.random.key(10 + i))
        panel(fig.add_subplot(2, 4, 5 + i), img, title, interpolation="bicubic")
    save(fig, args.output)


if __name__ == "__main__":
    main()
