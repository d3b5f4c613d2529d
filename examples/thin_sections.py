"""Polycrystalline thin sections under crossed polars: a quartzite, a marble and a gabbro.

    python examples/thin_sections.py [--output docs/thin_sections.png]

Voronoi grain sections, 30 µm thick, 2 mm across, c-axes (and the gabbro's biaxial
indicatrices) uniform over the orientations, rendered orthoscopically with the default
Monte Carlo sampler, at two stage angles (grains go extinct and light up as the stage
turns). The gabbro mixes three biaxial phases: plagioclase An60 (half the grains), augite
and olivine Fo85.
"""

from __future__ import annotations

import argparse
import time
import warnings

import jax
from _figures import Figure, panel, save

import tsjax


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default="docs/thin_sections.png")
    parser.add_argument("--rays", type=int, default=2**25)
    args = parser.parse_args()
    rocks = [
        ("quartzite (quartz, 80 grains)",
         tsjax.voronoi_section(tsjax.mineral("quartz"), 80, 2000.0, jax.random.key(1))),
        ("marble (calcite, 60 grains)",
         tsjax.voronoi_section(tsjax.mineral("calcite"), 60, 2000.0, jax.random.key(2))),
        ("gabbro (plagioclase An60, augite, olivine Fo85)",
         tsjax.voronoi_section([tsjax.plagioclase(60), tsjax.biaxial_mineral("augite"),
                                tsjax.olivine(85)], 70, 2000.0, jax.random.key(3),
                               fractions=[0.5, 0.3, 0.2])),
    ]
    stages = (0.0, 30.0)
    fig = Figure(figsize=(7.5, 11.4), dpi=110)
    warnings.filterwarnings("ignore", category=tsjax.ValidRangeWarning)  # 589 nm data
    t0 = time.perf_counter()
    for r, (name, section) in enumerate(rocks):
        for c, stage in enumerate(stages):
            scope = tsjax.Microscope(section, field_of_view_um=2000.0, stage_deg=stage)
            img = tsjax.render(scope, shape=(256, 256), n_rays=args.rays, key=jax.random.key(c))
            ax = fig.add_subplot(len(rocks), len(stages), r * len(stages) + c + 1)
            panel(ax, img, f"{name}\n30 µm, crossed polars, stage {stage:.0f}°")
    save(fig, args.output, f" in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
