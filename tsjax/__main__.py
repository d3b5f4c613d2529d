"""Command line: ``python -m tsjax demo`` renders a picture with no arguments.

    python -m tsjax demo [--output demo.png] [--rays 20000000]
    python -m tsjax michel-levy [--output michel_levy.png]
"""

from __future__ import annotations

import argparse
import time


def _demo(output: str, n_rays: int) -> None:
    import jax
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    import tsjax

    calcite, quartz = tsjax.mineral("calcite"), tsjax.mineral("quartz")
    panels = [
        ("Calcite 30 µm, optic axis ⊥ section\nconoscopic, NA 0.85",
         tsjax.Microscope(tsjax.Plate(calcite, 30.0, 0.0), mode="conoscopic"), (160, 160)),
        ("Calcite 30 µm, axis tilted 12°\nconoscopic, NA 0.85",
         tsjax.Microscope(tsjax.Plate(calcite, 30.0, 12.0, 30.0), mode="conoscopic"),
         (160, 160)),
        ("Quartz 100 µm, axis in the section at 45°\nconoscopic, NA 0.85",
         tsjax.Microscope(tsjax.Plate(quartz, 100.0, 90.0, 45.0), mode="conoscopic"),
         (160, 160)),
    ]
    fig = Figure(figsize=(3.2 * len(panels), 3.7), dpi=110)
    t0 = time.perf_counter()
    for k, (title, scope, shape) in enumerate(panels):
        img = tsjax.render(scope, shape=shape, n_rays=n_rays, key=jax.random.key(k))
        ax = fig.add_subplot(1, len(panels), k + 1)
        ax.imshow(img.srgb, interpolation="bicubic")
        ax.set_title(title, fontsize=9)
        ax.set_axis_off()
    fig.suptitle(f"tsjax: Monte Carlo interference figures between crossed polars "
                 f"({len(panels)} × {n_rays:.0e} rays)", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.9))
    fig.savefig(output)
    print(f"wrote {output} in {time.perf_counter() - t0:.1f} s")


def _michel_levy(output: str) -> None:
    import tsjax

    fig = tsjax.plot_michel_levy()
    fig.savefig(output, dpi=110)
    print(f"wrote {output}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m tsjax", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="render conoscopic figures to a PNG")
    demo.add_argument("--output", default="demo.png")
    demo.add_argument("--rays", type=int, default=20_000_000, help="rays per panel")
    chart = sub.add_parser("michel-levy", help="draw the Michel-Lévy chart to a PNG")
    chart.add_argument("--output", default="michel_levy.png")
    args = parser.parse_args(argv)
    if args.command == "demo":
        if args.rays < 1:
            parser.error("--rays must be positive")
        _demo(args.output, args.rays)
    else:
        _michel_levy(args.output)


if __name__ == "__main__":
    main()
