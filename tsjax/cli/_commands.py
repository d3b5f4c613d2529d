"""The forward model's commands: ``tsjax demo``, ``tsjax render``, ``tsjax chart``
(alias ``michel-levy``). Heavy imports happen inside the ``run_*`` functions."""

from __future__ import annotations

import argparse
import json
import os
import time

from ._main import (
    CLIError,
    add_cache_options,
    add_progress_options,
    apply_cache_options,
    command_line,
    finite_float,
    floats_list,
    image_size,
    indices_material,
    names_list,
    nonnegative_float,
    nonnegative_int,
    positive_float,
    positive_int,
    show_progress,
    version,
    writable_path,
)

MODES = ("orthoscopic", "conoscopic", "wedge")


def analyzer_angle(text: str):
    """``--analyzer-deg``: an angle in degrees, or ``out`` (None: plane-polarised light)."""
    if text.strip().lower() == "out":
        return None
    try:
        return finite_float(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"expected a finite number of degrees or 'out', got "
                                         f"{text!r}") from None
ACCESSORIES = ("none", "gypsum", "mica", "quartz_wedge")
TIFF_SCALE = 65535  # a 16-bit TIFF holds round(transmittance × this)

# ------------------------------------------------------------------------------------------
# demo (unchanged from the first command line)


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


def run_demo(args) -> int:
    apply_cache_options(args)
    _demo(writable_path(args.output, "--output"), args.rays)
    return 0


# ------------------------------------------------------------------------------------------
# render


def _material(args):
    import tsjax

    material = indices_material(args)
    handedness = getattr(args, "handedness", None)
    absorbing = bool(getattr(args, "absorbing", False))
    if material is not None:
        if handedness is not None:
            raise CLIError("--handedness: give it with --mineral (an optically active "
                           "mineral of tsjax's data, quartz), not with --n-o/--n-e")
        if absorbing:
            raise CLIError("--absorbing: give it with --mineral (a coloured mineral of "
                           "tsjax's data, schorl), not with --n-o/--n-e")
        return material
    try:
        name = args.mineral or "calcite"
        if (name.strip().lower() not in tsjax.minerals()
                and name.strip().lower() in tsjax.biaxial_minerals()):
            if handedness is not None:
                raise CLIError(f"--handedness: {name} is biaxial; optical activity is "
                               "modelled for uniaxial crystals (quartz)")
            return tsjax.biaxial_mineral(name, absorbing=absorbing)
        if name.strip().lower() not in tsjax.minerals():
            raise ValueError
        return tsjax.mineral(name, handedness=handedness, absorbing=absorbing)
    except ValueError as e:
        for flag, given in (("handedness", handedness is not None), ("absorbing", absorbing)):
            if given and str(e).startswith(f"{flag}"):
                raise CLIError(f"--{flag}: {str(e).removeprefix(f'{flag}: ')}") from None
        if handedness is not None and str(e):
            raise CLIError(f"--handedness: {str(e).removeprefix('handedness: ')}") from None
        known = ", ".join(tsjax.minerals())
        raise CLIError(f"--mineral: unknown mineral {args.mineral!r}; known: {known}; and "
                       f"the biaxial ones of tsjax.biaxial_minerals()") from None


def _defaults(args):
    """The mode-dependent defaults (see the options' help)."""
    wedge = args.mode == "wedge"
    ortho = args.mode != "conoscopic"
    thickness = args.thickness_um if args.thickness_um is not None else (0.0 if wedge else 30.0)
    tilt = args.tilt_deg if args.tilt_deg is not None else (90.0 if ortho else 0.0)
    azimuth = args.azimuth_deg if args.azimuth_deg is not None else (45.0 if ortho else 0.0)
    fov = args.field_of_view_um if args.field_of_view_um is not None else (
        200.0 if wedge else 1000.0)
    size = image_size(args.size) if args.size else ((64, 256) if wedge else (128, 128))
    return thickness, tilt, azimuth, fov, size


def wedge_angle(args) -> float:
    return 3.0 if args.wedge_angle_deg is None else args.wedge_angle_deg


def euler_matrix(phi1_deg, phi_deg, phi2_deg):
    """Bunge's z-x-z Euler angles (degrees) → the rotation Rz(φ₁) Rx(Φ) Rz(φ₂), (3, 3) nested
    lists: its columns the indicatrix X, Y, Z in the specimen frame."""
    import math

    c1, s1 = math.cos(math.radians(phi1_deg)), math.sin(math.radians(phi1_deg))
    c, s = math.cos(math.radians(phi_deg)), math.sin(math.radians(phi_deg))
    c2, s2 = math.cos(math.radians(phi2_deg)), math.sin(math.radians(phi2_deg))
    return [[c1 * c2 - s1 * c * s2, -c1 * s2 - s1 * c * c2, s1 * s],
            [s1 * c2 + c1 * c * s2, -s1 * s2 + c1 * c * c2, -c1 * s],
            [s * s2, s * c2, c]]


def _specimen(args, material, thickness, tilt, azimuth):
    import tsjax

    if args.mode != "wedge" and args.wedge_angle_deg is not None:
        raise CLIError("--wedge-angle-deg applies to --mode wedge only")
    if isinstance(material, tsjax.BiaxialMaterial):
        for flag, v in (("--tilt-deg", args.tilt_deg), ("--azimuth-deg", args.azimuth_deg)):
            if v is not None:
                raise CLIError(f"{flag}: {material.name} is biaxial: orient its indicatrix "
                               "with --euler-deg")
        r = euler_matrix(*(args.euler_deg or (0.0, 0.0, 0.0)))
        if args.mode == "wedge":
            return tsjax.Wedge(material, wedge_angle(args), thickness, orientation=r)
        return tsjax.Plate(material, thickness, orientation=r)
    if args.euler_deg is not None:
        raise CLIError("--euler-deg orients a biaxial mineral; orient a uniaxial one with "
                       "--tilt-deg and --azimuth-deg")
    if args.mode == "wedge":
        return tsjax.Wedge(material, wedge_angle(args), thickness, tilt, azimuth)
    return tsjax.Plate(material, thickness, tilt, azimuth)


def _microscope(args, material, thickness, tilt, azimuth, fov):
    import tsjax

    specimen = _specimen(args, material, thickness, tilt, azimuth)
    if args.accessory == "none":
        if args.insertion is not None:
            raise CLIError("--insertion applies to --accessory quartz_wedge only")
        accessory = None
    elif args.accessory == "quartz_wedge":
        accessory = tsjax.QuartzWedge(insertion=0.5 if args.insertion is None
                                      else args.insertion)
    else:
        if args.insertion is not None:
            raise CLIError("--insertion applies to --accessory quartz_wedge only")
        accessory = args.accessory
    return tsjax.Microscope(
        specimen, mode="conoscopic" if args.mode == "conoscopic" else "orthoscopic",
        polarizer_deg=args.polarizer_deg, analyzer_deg=args.analyzer_deg,
        stage_deg=args.stage_deg, na=args.na, field_of_view_um=fov, accessory=accessory,
        mounting=None if args.mounting == "none" else "standard", model=args.model,
        conoscope=args.conoscope,
    )


def _is_biaxial(material) -> bool:
    return hasattr(material, "n_beta")


def _orientation_meta(args, material, tilt, azimuth) -> dict:
    if _is_biaxial(material):
        return dict(euler_deg=list(args.euler_deg or (0.0, 0.0, 0.0)))
    return dict(tilt_deg=tilt, azimuth_deg=azimuth)


def _metadata(args, material, img, scope, thickness, tilt, azimuth, fov, shape, seconds):
    """What the render was: enough to make it again."""
    out = dict(
        tsjax_version=version(), command=command_line(args),
        mode=args.mode, material=material.name, material_source=material.source,
        handedness=getattr(args, "handedness", None),
        absorbing=bool(getattr(args, "absorbing", False)),
        thickness_um=thickness, **_orientation_meta(args, material, tilt, azimuth),
        stage_deg=args.stage_deg, polarizer_deg=args.polarizer_deg,
        analyzer_deg=args.analyzer_deg, accessory=args.accessory,
        mounting=args.mounting, model=args.model, illuminant=img.illuminant,
        image_shape=list(shape), n_rays=int(img.n_rays), sampler=args.sampler, seed=args.seed,
        wavelength_bins=int(img.spectrum.shape[-1]), seconds=round(seconds, 3),
        units=dict(spectrum="transmittance (power out / power in after the polariser)",
                   wavelengths="nm", thickness="um", angles="degrees"),
    )
    if args.mode == "conoscopic":
        out.update(na=args.na, conoscope=args.conoscope)
    else:
        out.update(field_of_view_um=fov)
    if args.mode == "wedge":
        out.update(wedge_angle_deg=wedge_angle(args))
    if args.accessory == "quartz_wedge":
        out.update(insertion=float(scope.accessory.insertion))
    return out


def _write_spectrum(path, img, meta):
    import numpy as np

    spectrum = np.asarray(img.spectrum, dtype=np.float32)
    wavelengths = np.asarray(img.wavelengths_nm, dtype=np.float64)
    edges = np.asarray(img.bin_edges_nm, dtype=np.float64)
    ext = os.path.splitext(path)[1].lower()
    if ext == ".npz":
        np.savez_compressed(
            path, spectrum=spectrum, wavelengths_nm=wavelengths, bin_edges_nm=edges,
            srgb=np.asarray(img.srgb, dtype=np.float32),
            xyz=np.asarray(img.xyz, dtype=np.float32),
            metadata=np.array(json.dumps(meta)),
        )
    elif ext in (".tif", ".tiff"):
        import tifffile

        clipped = int(np.sum((spectrum < 0) | (spectrum > 1)))
        data = np.round(np.clip(spectrum, 0.0, 1.0) * TIFF_SCALE).astype(np.uint16)
        tiff_meta = dict(
            meta, axes="CYX", scale=TIFF_SCALE,
            scaling=f"value = round(transmittance x {TIFF_SCALE}), clipped to [0, 1] "
                    f"({clipped} values clipped); page k is the bin centred at "
                    "wavelengths_nm[k]",
            wavelengths_nm=[round(float(v), 6) for v in wavelengths],
            bin_edges_nm=[round(float(v), 6) for v in edges],
        )
        # (L, H, W): one page per wavelength bin; the description holds the metadata as JSON
        tifffile.imwrite(path, np.moveaxis(data, -1, 0), photometric="minisblack",
                         metadata=tiff_meta)
    else:
        raise CLIError(f"--spectrum {path!r}: the spectral image is written as .npz or "
                       ".tif/.tiff, got {ext or 'no extension'!r}")


def run_render(args) -> int:
    thickness, tilt, azimuth, fov, shape = _defaults(args)
    if args.sampler == "quadrature" and args.rays is not None:
        raise CLIError("--rays applies to the Monte Carlo sampler; the quadrature sampler "
                       "traces a fixed grid (use --points-per-pixel, --samples-per-bin)")
    if args.sampler == "mc" and (args.points_per_pixel or args.samples_per_bin):
        raise CLIError("--points-per-pixel and --samples-per-bin apply to --sampler "
                       "quadrature")
    writable_path(args.output, "--output")
    if args.spectrum:
        writable_path(args.spectrum, "--spectrum")
        if os.path.splitext(args.spectrum)[1].lower() not in (".npz", ".tif", ".tiff"):
            raise CLIError(f"--spectrum {args.spectrum!r}: give a .npz, .tif or .tiff file")
    apply_cache_options(args)

    import jax

    import tsjax

    material = _material(args)
    scope = _microscope(args, material, thickness, tilt, azimuth, fov)
    if args.sampler == "quadrature":
        sampler = tsjax.Quadrature(args.points_per_pixel or 1, args.samples_per_bin or 4)
    else:
        sampler = tsjax.MonteCarlo()
    t0 = time.perf_counter()
    img = tsjax.render(scope, shape, n_rays=args.rays, key=jax.random.key(args.seed),
                       sampler=sampler, wavelength_bins=args.wavelength_bins,
                       illuminant=args.illuminant,
                       # on a terminal the library's own rule: a bar for renders of 8
                       # batches (1.3e8 rays) or more
                       progress=None if show_progress(args) and args.progress is None
                       else show_progress(args))
    jax.block_until_ready(img.spectrum)
    seconds = time.perf_counter() - t0
    img.save(args.output, scale=args.scale)
    wrote = [args.output]
    if args.spectrum:
        meta = _metadata(args, material, img, scope, thickness, tilt, azimuth, fov, shape,
                         seconds)
        _write_spectrum(args.spectrum, img, meta)
        wrote.append(args.spectrum)
    active = f" ({args.handedness}-handed)" if getattr(args, "handedness", None) else ""
    active += " (absorbing)" if getattr(args, "absorbing", False) else ""
    if _is_biaxial(material):
        e = args.euler_deg or (0.0, 0.0, 0.0)
        where = f"Euler ({e[0]:g}°, {e[1]:g}°, {e[2]:g}°)"
    else:
        where = f"tilt {tilt:g}°, azimuth {azimuth:g}°"
    what = (f"{material.name}{active} {thickness:g} µm, {where}"
            + (f", wedge {wedge_angle(args):g}°" if args.mode == "wedge" else "")
            + (", analyser out" if args.analyzer_deg is None else ""))
    print(f"wrote {', '.join(wrote)}: {shape[0]}×{shape[1]} {args.mode}, {what}; "
          f"{img.n_rays:.3g} rays in {seconds:.2f} s")
    return 0


# ------------------------------------------------------------------------------------------
# chart


def _mineral_lines(ax, names, max_r, max_d):
    """Lines of the named minerals' |birefringence| at 589.3 nm, labelled by name."""
    import tsjax

    drawn = []
    for name in names:
        try:
            m = tsjax.mineral(name)
        except ValueError:
            try:  # a biaxial mineral's line is its largest birefringence, n_γ − n_α
                m = tsjax.biaxial_mineral(name)
            except ValueError:
                raise CLIError(f"--minerals: unknown mineral {name!r}; known: "
                               f"{', '.join(tsjax.minerals())}, and the biaxial "
                               f"{', '.join(tsjax.biaxial_minerals())}") from None
        dn = abs(float(m.birefringence(589.3)))
        if dn == 0:
            raise CLIError(f"--minerals: {m.name} is isotropic (|Δn| = 0 at 589.3 nm): it "
                           "has no line on the chart")
        slope = dn * 1000.0  # nm of retardation per µm of thickness
        if slope * max_d <= max_r:  # leaves through the top
            x_end, y_end = slope * max_d, max_d
            text = dict(xy=(x_end, y_end), xytext=(0, 3), ha="left", va="bottom",
                        rotation=50, rotation_mode="anchor")
        else:  # leaves through the right edge
            x_end, y_end = max_r, max_r / slope
            text = dict(xy=(x_end, y_end), xytext=(3, 0), ha="left", va="center")
        ax.plot([0.0, x_end], [0.0, y_end], color="k", lw=1.0, zorder=3, gid="mineral")
        ax.annotate(f"{m.name} {dn:.4f}", textcoords="offset points", fontsize=8,
                    annotation_clip=False, **text)
        drawn.append((m.name, dn))
    return drawn


def run_chart(args) -> int:
    writable_path(args.output, "--output")
    apply_cache_options(args)
    import tsjax

    dispersion = None
    if args.dispersion is not None:
        try:
            dispersion = tsjax.mineral(args.dispersion)
        except ValueError:
            raise CLIError(f"--dispersion: unknown mineral {args.dispersion!r}; known: "
                           f"{', '.join(tsjax.minerals())}") from None
    if args.birefringences is not None:
        biref = args.birefringences
    elif args.minerals:
        biref = ()  # the minerals' lines instead of the generic ones
    else:
        biref = (0.009, 0.018, 0.03, 0.06, 0.1, 0.172)
    if any(b <= 0 for b in biref):
        raise CLIError(f"--birefringences must be > 0, got {biref}")
    fig = tsjax.plot_michel_levy(args.max_retardation_nm, args.max_thickness_um, biref,
                                 polars=args.polars, dispersion=dispersion)
    drawn = []
    if args.minerals:
        drawn = _mineral_lines(fig.axes[0], args.minerals, args.max_retardation_nm,
                               args.max_thickness_um)
    fig.savefig(args.output, dpi=args.dpi)
    lines = ", ".join(f"{n} {dn:.4f}" for n, dn in drawn)
    print(f"wrote {args.output}" + (f" (|Δn| at 589.3 nm: {lines})" if lines else ""))
    return 0


# ------------------------------------------------------------------------------------------
# parsers


RENDER_EPILOG = """\
defaults by mode:
  conoscopic   128x128, optic axis normal (--tilt-deg 0 --azimuth-deg 0), NA 0.85
  orthoscopic  128x128, axis in the section at 45 degrees (--tilt-deg 90 --azimuth-deg 45),
               field of view 1000 um
  wedge        64x256, a 3 degree wedge from 0 um at the left edge (--thickness-um 0),
               axis in the section at 45 degrees, field of view 200 um
The specimen is calcite 30 um unless given; polars crossed (0, 90); a mounted section.

outputs: --output is an sRGB PNG. --spectrum x.npz holds spectrum (H, W, L) float32
transmittance, wavelengths_nm (L,) bin centres, bin_edges_nm (L+1,), srgb, xyz and
metadata (a JSON string: the scene, rays, seed, version). --spectrum x.tif is a 16-bit
TIFF, one page per wavelength bin: value = round(transmittance x 65535) (clipped to
[0, 1]); its description (JSON) holds wavelengths_nm, bin_edges_nm, scale and the scene.

examples:
  tsjax render --mode conoscopic --mineral calcite --thickness-um 30 --size 128x128
  tsjax render --mode conoscopic --mineral quartz --thickness-um 200 --accessory gypsum \\
      --na 0.5 --output sign.png
  tsjax render --mineral quartz --thickness-um 30 --stage-deg 20 --spectrum q.npz
  tsjax render --mode wedge --mineral quartz --wedge-angle-deg 2 --output wedge.png
  tsjax render --mode conoscopic --mineral quartz --handedness right --thickness-um 3000 \
      --tilt-deg 0 --na 0.3
  tsjax render --n-o 1.544 --n-e 1.553 --sampler quadrature --size 32x32 --spectrum s.tif
"""

CHART_EPILOG = """\
The background is the interference colour of each retardation (a plate at 45 degrees
between the polars, CIE D65, the CIE 1931 observer); lines of constant birefringence run
from the origin. --minerals draws the named minerals' lines (|n_e - n_o| at 589.3 nm,
or n_gamma - n_alpha for a biaxial mineral, from tsjax's data) labelled by name, instead
of the generic ones (give --birefringences too to keep those).

examples:
  tsjax chart                                   # michel_levy.png
  tsjax chart --minerals quartz,calcite,apatite,zircon --max-thickness-um 40
  tsjax chart --minerals quartz,albite,augite,forsterite,muscovite
  tsjax chart --max-retardation-nm 3000 --dispersion calcite --output calcite_chart.png
"""

DEMO_EPILOG = """\
example:
  tsjax demo --output demo.png --rays 20000000
"""


def register(sub) -> None:
    # demo ------------------------------------------------------------------------------
    demo = sub.add_parser("demo", help="render conoscopic figures to a PNG",
                          description="Render three conoscopic figures (calcite and quartz\n"
                                      "sections between crossed polars) to a PNG.",
                          epilog=DEMO_EPILOG)
    demo.add_argument("--output", default="demo.png")
    demo.add_argument("--rays", type=positive_int, default=20_000_000, help="rays per panel")
    add_cache_options(demo)
    demo.set_defaults(run=run_demo)

    # render ----------------------------------------------------------------------------
    r = sub.add_parser(
        "render", help="render an orthoscopic image, a conoscopic figure or a wedge",
        description="Render what the polarising microscope shows: a section in parallel\n"
                    "light (orthoscopic), converging light (conoscopic) or a wedge.",
        epilog=RENDER_EPILOG)
    r.add_argument("--mode", choices=MODES, default="orthoscopic",
                   help="what is rendered")
    s = r.add_argument_group("specimen")
    s.add_argument("--mineral", metavar="NAME",
                   help="a mineral of tsjax's data (quartz, calcite, ...; see "
                        "tsjax.minerals(); biaxial ones, tsjax.biaxial_minerals(), take "
                        "--euler-deg); default calcite")
    s.add_argument("--n-o", type=finite_float, metavar="N",
                   help="ordinary index, constant over the spectrum (with --n-e, instead "
                        "of --mineral)")
    s.add_argument("--n-e", type=finite_float, metavar="N", help="extraordinary index")
    s.add_argument("--handedness", choices=("right", "left"),
                   help="optical activity of an active mineral (quartz): right-handed "
                        "(dextrorotatory) or left-handed; default: left out, as thin "
                        "sections may (a thick basal plate shows a coloured centre)")
    s.add_argument("--absorbing", action="store_true",
                   help="give a coloured mineral its absorption (tsjax.data.absorption: "
                        "schorl, biotite, hornblende, glaucophane), for its body colour and "
                        "pleochroism; see --analyzer-deg out")
    s.add_argument("--euler-deg", type=finite_float, nargs=3, metavar=("PHI1", "PHI", "PHI2"),
                   help="a biaxial mineral's indicatrix orientation: Bunge's z-x-z Euler "
                        "angles (X, Y, Z the columns of Rz(PHI1) Rx(PHI) Rz(PHI2); PHI is Z's "
                        "angle to the normal); default 0 0 0, a section normal to Z")
    s.add_argument("--thickness-um", type=nonnegative_float, metavar="D",
                   help="thickness in um (wedge: at its thin, left edge); default 30 "
                        "(wedge 0)")
    s.add_argument("--tilt-deg", type=finite_float, metavar="T",
                   help="optic axis' tilt from the section normal; default by mode, below")
    s.add_argument("--azimuth-deg", type=finite_float, metavar="A",
                   help="optic axis' azimuth from +x towards +y; default by mode")
    s.add_argument("--wedge-angle-deg", type=nonnegative_float, metavar="ALPHA",
                   help="the wedge's angle (--mode wedge); default 3")
    m = r.add_argument_group("microscope")
    m.add_argument("--stage-deg", type=finite_float, default=0.0, metavar="DEG",
                   help="stage rotation (counter-clockwise)")
    m.add_argument("--polarizer-deg", type=finite_float, default=0.0, metavar="DEG",
                   help="polariser's transmission axis from +x")
    m.add_argument("--analyzer-deg", type=analyzer_angle, default=90.0, metavar="DEG",
                   help="analyser's transmission axis (90: crossed polars), or 'out': "
                        "plane-polarised light")
    m.add_argument("--accessory", choices=ACCESSORIES, default="none",
                   help="plate in the tube, slow direction NE-SW: gypsum (550 nm), mica "
                        "(147 nm), quartz_wedge (0-2200 nm)")
    m.add_argument("--insertion", type=nonnegative_float, metavar="F",
                   help="how far the quartz wedge is in, 0-1; default 0.5")
    m.add_argument("--na", type=positive_float, default=0.85,
                   help="numerical aperture of the conoscope")
    m.add_argument("--conoscope", choices=("aplanatic", "two_lens"), default="aplanatic",
                   help="image point -> direction mapping in conoscopy")
    m.add_argument("--field-of-view-um", type=positive_float, metavar="W",
                   help="width of the orthoscopic field in um; default 1000 (wedge 200)")
    m.add_argument("--mounting", choices=("standard", "none"), default="standard",
                   help="a mounted section (glass, balsam) or a bare crystal in air")
    m.add_argument("--model", choices=("fresnel", "projection"), default="fresnel",
                   help="exact Fresnel faces or the lossless projection model")
    m.add_argument("--illuminant", default="D65",
                   help="the lamp: D65, A (tungsten-halogen), LED-B1 ... (colour-science "
                        "names)")
    c = r.add_argument_group("render")
    c.add_argument("--size", nargs="+", metavar="HxW",
                   help="image size in pixels: HxW, or H W; default by mode")
    c.add_argument("--rays", type=positive_int, metavar="N",
                   help="Monte Carlo rays (1e7 works); default 16 per pixel and bin")
    c.add_argument("--sampler", choices=("mc", "quadrature"), default="mc",
                   help="Monte Carlo or the deterministic quadrature grid")
    c.add_argument("--points-per-pixel", type=positive_int, metavar="P",
                   help="quadrature: P x P points in each pixel; default 1")
    c.add_argument("--samples-per-bin", type=positive_int, metavar="M",
                   help="quadrature: wavelengths per bin; default 4")
    c.add_argument("--wavelength-bins", type=positive_int, default=40, metavar="L",
                   help="wavelength bins over 380-780 nm")
    c.add_argument("--seed", type=nonnegative_int, default=0, help="random seed")
    o = r.add_argument_group("output")
    o.add_argument("--output", default="render.png", metavar="PNG", help="the sRGB image")
    o.add_argument("--scale", type=positive_int, default=1, metavar="K",
                   help="write each pixel as K x K")
    o.add_argument("--spectrum", metavar="FILE",
                   help="also write the spectral image: .npz or 16-bit .tif/.tiff")
    add_progress_options(r)
    add_cache_options(r)
    r.set_defaults(run=run_render)

    # chart -----------------------------------------------------------------------------
    ch = sub.add_parser(
        "chart", aliases=["michel-levy"], help="draw the Michel-Lévy chart to a PNG",
        description="Draw the Michel-Lévy chart of interference colours against\n"
                    "retardation and thickness.", epilog=CHART_EPILOG)
    ch.add_argument("--output", default="michel_levy.png", metavar="PNG")
    ch.add_argument("--max-retardation-nm", type=positive_float, default=1800.0,
                    metavar="NM", help="right edge of the chart")
    ch.add_argument("--max-thickness-um", type=positive_float, default=50.0, metavar="UM",
                    help="top edge of the chart")
    ch.add_argument("--birefringences", type=floats_list, metavar="DN,DN,...",
                    help="lines of constant |Δn| (default 0.009,0.018,0.03,0.06,0.1,0.172 "
                         "unless --minerals)")
    ch.add_argument("--minerals", type=names_list, metavar="NAME,NAME,...",
                    help="draw these minerals' birefringence lines, labelled")
    ch.add_argument("--dispersion", metavar="MINERAL",
                    help="colours with this mineral's birefringence dispersion")
    ch.add_argument("--polars", choices=("crossed", "parallel"), default="crossed")
    ch.add_argument("--dpi", type=positive_int, default=110)
    add_cache_options(ch)
    ch.set_defaults(run=run_chart)


__all__ = ["register", "run_render", "run_chart", "run_demo"]
