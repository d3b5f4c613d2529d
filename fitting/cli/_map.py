"""``tsjax map``: the c-axis map, the grains, the pole figure and the fabric of a section
from a stack of images (`fitting.fit_orthoscopic_map`), plugged into the ``tsjax``
command through the ``tsjax.commands`` entry points (see `tsjax.internal`). Heavy imports
happen inside ``run_map``."""

from __future__ import annotations

import json
import os
import sys
import time

from tsjax.internal import (
    CLIError,
    Phases,
    add_cache_options,
    add_progress_options,
    apply_cache_options,
    command_line,
    existing_file,
    finite_float,
    positive_float,
    positive_int,
    show_progress,
    version,
    writable_path,
)

from ._fit import FIT_ACCESSORIES, _accessory, _load_image, _load_mask, _per_image

MAP_EPILOG = """\
examples:
  # the fabric analyser's way: crossed polars turned together, then four oblique beams
  tsjax map p0.png p22.png p45.png p67.png ox.png oy.png o-x.png o-y.png \\
      --polarizer 0 22.5 45 67.5 22.5 67.5 22.5 67.5 \\
      --illumination 0,0 0,0 0,0 0,0 0.15,0 0,0.15 -0.15,0 0,-0.15 \\
      --mineral quartz --thickness-um 30 --pixel-um 10 \\
      --output map.png --pole-figure poles.png --csv grains.csv --report map.json
  # the stage turned (the images are registered back to the stage-0 frame), gypsum in two
  tsjax map s0.png s22.png s45.png s67.png g0.png g22.png --stage 0 22.5 45 67.5 0 22.5 \\
      --accessory none none none none gypsum gypsum

Every image needs its settings: --stage and --polarizer take one angle per image (or
one for all); --illumination one KX,KY per image (0,0: normal incidence). Without
--mineral and --thickness-um only the retardation and slow-direction maps come out."""


def _beam(text: str):
    parts = text.split(",")
    try:
        kx, ky = (float(p) for p in parts)
    except ValueError:
        raise CLIError(f"--illumination: expected KX,KY (e.g. 0.15,0), got {text!r}") from None
    return None if kx == 0 and ky == 0 else (kx, ky)


def _angles(values, n, flag):
    return [0.0] * n if values is None else [float(v) for v in _per_image(values, n, flag)]


def run_map(args) -> int:
    paths = list(args.images)
    n = len(paths)
    for flag, path in (("--output", args.output), ("--pole-figure", args.pole_figure),
                       ("--csv", args.csv), ("--pixels-csv", args.pixels_csv),
                       ("--report", args.report)):
        if path is not None:
            writable_path(path, flag)
    stage = _angles(args.stage, n, "--stage")
    pol = _angles(args.polarizer, n, "--polarizer")
    accessory = [_accessory(a) for a in _per_image(args.accessory, n, "--accessory")]
    beams = None if args.illumination is None else [
        _beam(b) for b in _per_image(args.illumination, n, "--illumination")]
    for p in paths:
        existing_file(p, "IMAGE")
    if args.thickness_um is not None and args.mineral is None:
        raise CLIError("--thickness-um needs --mineral (the c-axis needs both)")
    apply_cache_options(args)
    import numpy as np

    import fitting

    t0 = time.perf_counter()
    with Phases(["read", "fit", "segment", "write"], "tsjax map", show_progress(args)) as bar:
        bar.start("reading")
        images = [_load_image(p, "IMAGE", linear=args.linear, page=None, allow_constant=True)
                  for p in paths]
        if len({im.shape for im in images}) > 1:
            raise CLIError("IMAGE: the images differ in shape: "
                           + ", ".join(f"{p} {im.shape[:2]}" for p, im in
                                       zip(paths, images, strict=True)))
        mask = None if args.mask is None else _load_mask(args.mask, images[0].shape[:2])
        bar.done()
        bar.start("fitting pixels")
        omap = fitting.fit_orthoscopic_map(
            np.stack(images), stage_deg=stage, polarizer_deg=pol, accessory=accessory,
            illumination=beams, material=args.mineral, thickness_um=args.thickness_um,
            mask=mask, registered=args.registered, pixel_um=args.pixel_um,
            mounting=None if args.mounting == "none" else "standard",
            illuminant=args.illuminant, wavelength_bins=args.wavelength_bins,
            fit_thickness=args.fit_thickness, background=args.background,
            vignetting=not args.no_vignetting, progress=False)
        bar.done()
        bar.start("segmenting")
        grains = omap.segment(threshold_deg=args.threshold_deg, min_size_px=args.min_size_px)
        bar.done()
        bar.start("writing")
        written = []
        has_axes = grains.c_axis is not None
        if args.output:
            if has_axes:
                omap.plot().savefig(args.output, dpi=110)
            else:
                _retardation_figure(omap).savefig(args.output, dpi=110)
            written.append(args.output)
        if args.pole_figure:
            if not has_axes:
                raise CLIError("--pole-figure needs the c-axes: give --mineral and "
                               "--thickness-um")
            grains.plot_pole_figure().savefig(args.pole_figure, dpi=110)
            written.append(args.pole_figure)
        if args.csv:
            grains.to_csv(args.csv)
            written.append(args.csv)
        if args.pixels_csv:
            omap.to_csv(args.pixels_csv, step=args.pixel_step)
            written.append(args.pixels_csv)
        fabric = grains.fabric() if has_axes else None
        if args.report:
            report = dict(
                command=command_line(args), tsjax_version=version(),
                images=[os.path.abspath(p) for p in paths], stage_deg=stage,
                polarizer_deg=pol, accessory=accessory, illumination=beams,
                mineral=args.mineral, thickness_um=omap.thickness_um,
                thickness_sigma_um=omap.thickness_sigma_um,
                gains=[float(g) for g in omap.gains],
                background=[float(b) for b in omap.background],
                vignetting=float(omap.vignetting), noise=float(omap.noise),
                believed_fraction=float(omap.believed[omap.mask].mean()),
                n_grains=len(grains),
                fitted_pixels=int(omap.mask.sum()),
                median_uncertainty_deg=float(np.nanmedian(grains.uncertainty_deg)),
                dip_resolved_fraction=float(np.mean(grains.dip_resolved)))
            if fabric is not None:
                report["fabric"] = dict(
                    eigenvalues=[float(v) for v in fabric.eigenvalues],
                    trend_deg=[float(v) for v in fabric.trend_deg],
                    plunge_deg=[float(v) for v in fabric.plunge_deg],
                    woodcock_k=_finite(fabric.woodcock_k),
                    strength_c=_finite(fabric.strength_c), shape=fabric.shape)
            with open(args.report, "w", encoding="utf-8") as f:
                json.dump(report, f, indent=2, allow_nan=False)
                f.write("\n")
            written.append(args.report)
        bar.done()
    print(f"{len(grains)} grains in {int(omap.mask.sum())} pixels; camera gains "
          + ", ".join(f"{g:.3f}" for g in omap.gains) + ", background "
          + ", ".join(f"{b:.4f}" for b in omap.background)
          + f", vignetting {omap.vignetting:+.3f}")
    believed = float(omap.believed[omap.mask].mean())
    if believed < 0.9:
        print(f"warning: the model explains only {believed:.0%} of the pixels within 4 × "
              f"the stack's noise ({omap.noise:.4f}): another mineral, a biaxial or strained "
              "grain, or a wrong material or thickness?", file=sys.stderr)
    if fabric is not None:
        print(fabric)
    print(f"wrote {', '.join(written) or 'nothing'} in {time.perf_counter() - t0:.1f} s")
    return 0


def _finite(v):
    """JSON has no infinity: a perfect cluster's K is written as null."""
    import math

    return float(v) if math.isfinite(v) else None


def _retardation_figure(omap):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 4))
    for k, (name, data, cmap) in enumerate((("retardation (nm)", omap.retardation_nm,
                                             "viridis"),
                                            ("slow direction (°)", omap.slow_axis_deg,
                                             "twilight"))):
        ax = fig.add_subplot(1, 2, k + 1)
        im = ax.imshow(data, cmap=cmap)
        ax.set_title(name)
        ax.set_axis_off()
        fig.colorbar(im, ax=ax, shrink=0.8)
    fig.tight_layout()
    return fig


def register(sub) -> None:
    p = sub.add_parser("map", help="c-axis map, grains and fabric of a section from a stack",
                       description="Fit every pixel of a section seen in a stack of "
                                   "orthoscopic images (stage or\npolars turned, the plate, "
                                   "oblique beams), find its grains, and write the\nc-axis "
                                   "map, the pole figure, the grain table and the fabric.",
                       epilog=MAP_EPILOG)
    p.add_argument("images", nargs="+", metavar="IMAGE",
                   help="the images of one section (PNG, JPEG, TIFF), all one size")
    p.add_argument("--stage", type=finite_float, nargs="+", metavar="DEG",
                   help="the stage angle of each IMAGE, or one for all (default 0)")
    p.add_argument("--polarizer", type=finite_float, nargs="+", metavar="DEG",
                   help="the polariser of each IMAGE (the analyser crossed), or one for all "
                        "(default 0)")
    p.add_argument("--accessory", choices=FIT_ACCESSORIES, nargs="+", metavar="PLATE",
                   help="none, gypsum or mica: one for all IMAGEs or one per IMAGE "
                        "(default none)")
    p.add_argument("--illumination", nargs="+", metavar="KX,KY",
                   help="the beam of each IMAGE as its reduced transverse wave vector "
                        "(0,0: normal incidence; 0.15,0: 8.6° in air from +x)")
    p.add_argument("--registered", action="store_true",
                   help="the stage-turned images are already registered to the stage-0 frame")
    p.add_argument("--mineral", help="the mineral (its optic sign and indices)")
    p.add_argument("--thickness-um", type=positive_float, metavar="UM",
                   help="the section's thickness (with --mineral: the tilt and c-axis)")
    p.add_argument("--fit-thickness", action="store_true",
                   help="fit one thickness for the section (0.7–1.4 × --thickness-um, "
                        "pinned by the oblique --illumination images)")
    p.add_argument("--background", action="store_true",
                   help="fit a background common to the stack (stray light: extinct grains "
                        "grey, not black)")
    p.add_argument("--no-vignetting", action="store_true",
                   help="hold the camera's radial fall-off at 0 (fitted by default)")
    p.add_argument("--mask", metavar="MASK", help="the section's pixels (white)")
    p.add_argument("--pixel-um", type=positive_float, metavar="UM",
                   help="the pixel size, for the coordinates in the tables")
    p.add_argument("--mounting", choices=("standard", "none"), default="standard",
                   help="a covered thin section, or a bare crystal")
    p.add_argument("--illuminant", default="D65", help="the lamp (D65, A, LED-B3, ...)")
    p.add_argument("--linear", action="store_true",
                   help="the images hold linear light (raw data), not sRGB")
    p.add_argument("--wavelength-bins", type=positive_int, metavar="N",
                   help="wavelength samples of the fit's physics (default: 12, more for "
                        "high orders)")
    p.add_argument("--threshold-deg", type=positive_float, default=3.0, metavar="DEG",
                   help="the misorientation inside a grain")
    p.add_argument("--min-size-px", type=positive_int, default=20, metavar="PX",
                   help="the smallest grain seed")
    p.add_argument("--output", default="map.png",
                   help="the c-axis map with its colour legend (PNG)")
    p.add_argument("--pole-figure", metavar="PNG", help="the grains' pole figure (PNG)")
    p.add_argument("--csv", metavar="CSV", help="the grain table (trend, plunge, ...)")
    p.add_argument("--pixels-csv", metavar="CSV", help="the pixel table")
    p.add_argument("--pixel-step", type=positive_int, default=1, metavar="N",
                   help="every N-th row and column in --pixels-csv")
    p.add_argument("--report", metavar="JSON", help="a JSON summary with the fabric")
    add_cache_options(p)
    add_progress_options(p)
    p.set_defaults(run=run_map)
