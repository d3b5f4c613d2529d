"""The inverse layer's commands: ``tsjax fit conoscopic``, ``tsjax fit orthoscopic`` and
``tsjax identify``, plugged into the ``tsjax`` command through the ``tsjax.commands``
entry points (see `tsjax.internal`). The parsers are built from its helpers;
heavy imports (the fits, hence JAX) happen inside the ``run_*`` functions."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from types import SimpleNamespace

from tsjax.internal import (
    CLIError,
    Phases,
    add_cache_options,
    add_progress_options,
    apply_cache_options,
    command_line,
    existing_file,
    finite_float,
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

FIT_ACCESSORIES = ("none", "gypsum", "mica")
CONOSCOPIC_FIXED = ("centre_x", "centre_y", "radius_px", "blur_px", "blur_encoded_px",
                    "aspect", "shear", "tilt_deg", "azimuth_deg", "n_mean")

# ------------------------------------------------------------------------------------------
# shared pieces


def _accessory(name):
    return None if name in (None, "none") else name


def _fixed_values(items, allowed):
    """``NAME=VALUE`` pairs → {name: float}."""
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or name not in allowed:
            raise CLIError(f"--fix {item!r}: expected NAME=VALUE with NAME one of "
                           f"{', '.join(allowed)}")
        try:
            out[name] = finite_float(value)
        except argparse.ArgumentTypeError as e:
            raise CLIError(f"--fix {item!r}: {e}") from None
    return out


def _load_mask(path, shape):
    """A mask image (PNG, TIFF, …) as a boolean (H, W) array: the grain where the mask is
    bright (grey level above half; an alpha channel, if any, is ignored)."""
    import numpy as np

    existing_file(path, "--mask")
    if path.lower().endswith((".tif", ".tiff")):
        import tifffile

        a = np.asarray(tifffile.imread(path))
    else:
        from PIL import Image

        with Image.open(path) as im:
            a = np.asarray(im)
    if a.ndim == 3:
        a = a[..., :3].mean(axis=-1) if a.shape[-1] >= 3 else a[..., 0]
    if a.ndim != 2:
        raise CLIError(f"--mask {path!r}: expected a 2-D image, got shape {a.shape}")
    top = float(np.iinfo(a.dtype).max) if a.dtype.kind in "iu" else 1.0
    mask = a.astype(float) > 0.5 * top
    if mask.shape != tuple(shape):
        raise CLIError(f"--mask {path!r}: its shape {mask.shape} is not the image's "
                       f"{tuple(shape)}")
    if not mask.any():
        raise CLIError(f"--mask {path!r}: selects no pixel (the grain is white in the mask)")
    return mask


def _load_image(path, what, *, linear, page, allow_constant=False):
    """A target image as linear RGB (H, W, 3); ``allow_constant``: a uniform image (a grain
    at extinction) is a valid target of an orthoscopic fit."""
    existing_file(path, what)
    import fitting

    if not allow_constant:
        try:
            return fitting.load_image(path, linear=linear, page=page)
        except ValueError as e:
            raise CLIError(f"{what} {path!r}: {_strip_where(e, path)}") from None
    from ..core import _image  # the decoding rules of load_image, without its
    # refusal of uniform images

    where = f"{what} {path!r}"
    (raw,) = _image._read_file(path, where, page=page, every_page=False)
    return _image._to_linear_rgb(raw, where, linear)


def _strip_where(e, path) -> str:
    """load_image's message without its own ``path_or_array ('…')`` prefix."""
    msg = str(e)
    prefix = f"path_or_array ('{path}')"
    if msg.startswith(prefix):
        return msg[len(prefix):].lstrip(": ")
    return msg


def _write_report(path, fit, inputs):
    report = fit.to_dict()
    report["input"] = inputs
    report["tsjax_version"] = version()
    with open(path, "w", encoding="utf-8") as f:
        json.dump(report, f, indent=2, allow_nan=False)
        f.write("\n")


def _fit_and_write(args, kind, do_fit, inputs):
    """Run ``do_fit()`` and write its report and plot, with a bar over those phases."""
    t0 = time.perf_counter()
    phases = ["fit", "report", "plot"]
    with Phases(phases, f"tsjax fit {kind}", show_progress(args)) as bar:
        bar.start("fitting")
        fit = do_fit()
        bar.done()
        bar.start("report")
        _write_report(args.report, fit, inputs)
        bar.done()
        bar.start("plot")
        fit.plot(args.plot)
        bar.done()
    print(fit)
    print(f"wrote {args.report} and {args.plot} in {time.perf_counter() - t0:.1f} s")
    if not fit.success:
        print(f"tsjax: warning: the fit is not to be believed: {fit.message}",
              file=sys.stderr)
    return 0


# ------------------------------------------------------------------------------------------
# fit conoscopic


def run_fit_conoscopic(args) -> int:
    known = _fixed_values(args.fix, CONOSCOPIC_FIXED)
    if ("tilt_deg" in known) != ("azimuth_deg" in known):
        raise CLIError("--fix: tilt_deg and azimuth_deg are fixed together")
    if args.crystal == "auto" and (args.mineral is not None or args.n_o is not None
                                   or args.n_e is not None):
        raise CLIError("--crystal auto decides the class of an unknown crystal; drop "
                       "--mineral (or --n-o/--n-e), or --crystal")
    writable_path(args.report, "--report")
    writable_path(args.plot, "--plot")
    existing_file(args.image, "IMAGE")
    apply_cache_options(args)
    import fitting

    image = _load_image(args.image, "IMAGE", linear=args.linear, page=args.page)
    mask = None if args.mask is None else _load_mask(args.mask, image.shape[:2])
    if args.mounting == "none":
        known["mounting"] = None
    material = indices_material(args)
    if material is not None and args.n_o == args.n_e:
        raise CLIError("--n-o and --n-e are equal: an isotropic crystal has no figure")
    material = args.mineral if material is None else material

    def do_fit():
        return fitting.fit_conoscopic(
            image, material=material, thickness_um=args.thickness_um, na=args.na,
            aperture=args.aperture, camera=args.camera,
            polarizer_deg=args.polarizer_deg, accessory=_accessory(args.accessory),
            mask=mask, colour=args.colour, gamma=args.gamma, background=args.background,
            vignetting=args.vignetting, robust=args.robust, illuminant=args.illuminant,
            wavelength_bins=args.wavelength_bins, max_steps=args.max_steps,
            crystal=args.crystal, **known)

    inputs = dict(command=command_line(args), image=os.path.abspath(args.image),
                  mineral=args.mineral, n_o=args.n_o, n_e=args.n_e,
                  thickness_um=args.thickness_um, na=args.na, aperture=args.aperture,
                  camera=args.camera, crystal=args.crystal,
                  accessory=_accessory(args.accessory), mask=args.mask,
                  polarizer_deg=args.polarizer_deg,
                  fixed={k: v for k, v in known.items() if k != "mounting"} or None)
    return _fit_and_write(args, "conoscopic", do_fit, inputs)


# ------------------------------------------------------------------------------------------
# fit orthoscopic


def _per_image(values, n, flag):
    """A flag's values (None, or a list) for ``n`` images: one for all, or one each."""
    from ..core._per_image import per_image

    one = values is not None and len(values) == 1
    try:
        return per_image(values[0] if one else values, n, flag)
    except ValueError:
        raise CLIError(f"{flag}: one value for all images or one per image ({n}), got "
                       f"{len(values)}") from None


def run_fit_orthoscopic(args) -> int:
    writable_path(args.report, "--report")
    writable_path(args.plot, "--plot")
    paths = list(args.images)
    n = len(paths)
    if len(args.stage) != n:
        raise CLIError(f"--stage: one angle per image ({n} images), got {len(args.stage)}")
    stages = list(args.stage)
    accessories = [_accessory(a) for a in _per_image(args.accessory, n, "--accessory")]
    if args.plate_images:
        plate_stage = args.plate_stage if args.plate_stage is not None else args.stage
        if len(plate_stage) != len(args.plate_images):
            raise CLIError(f"--plate-stage: one angle per plate image "
                           f"({len(args.plate_images)}), got {len(plate_stage)} (without "
                           "--plate-stage, --stage's angles are used)")
        paths += args.plate_images
        stages += list(plate_stage)
        accessories += [args.plate] * len(args.plate_images)
    elif args.plate_stage is not None:
        raise CLIError("--plate-stage goes with --plate-images")
    for p in paths:
        existing_file(p, "IMAGE")
    if args.mask is not None and len(args.mask) not in (1, len(paths)):
        raise CLIError(f"--mask: one mask for all images or one per image ({len(paths)}), "
                       f"got {len(args.mask)}")
    apply_cache_options(args)
    import fitting

    images = [_load_image(p, "IMAGE", linear=args.linear, page=None, allow_constant=True)
              for p in paths]
    shapes = {im.shape[:2] for im in images}
    mask = None
    if args.mask is not None:
        masks = [_load_mask(m, images[i].shape[:2]) for i, m in enumerate(args.mask)]
        mask = masks[0] if len(masks) == 1 else masks
        if len(masks) == 1 and len(shapes) > 1:
            raise CLIError("--mask: the images differ in shape; give one mask per image")

    def do_fit():
        return fitting.fit_orthoscopic(
            images, stage_deg=stages, accessory=accessories, material=args.mineral,
            thickness_um=args.thickness_um, sign=args.sign,
            polarizer_deg=args.polarizer_deg, analyzer_deg=args.analyzer_deg,
            mounting=None if args.mounting == "none" else "standard", mask=mask,
            colour=args.colour, illuminant=args.illuminant, fit_plate=args.fit_plate,
            stray_light=args.stray_light, wavelength_bins=args.wavelength_bins,
            max_steps=args.max_steps, max_retardation_nm=args.max_retardation_nm)

    inputs = dict(command=command_line(args),
                  images=[os.path.abspath(p) for p in paths], stage_deg=stages,
                  accessory=accessories, mineral=args.mineral, thickness_um=args.thickness_um,
                  sign=args.sign, mask=args.mask)
    return _fit_and_write(args, "orthoscopic", do_fit, inputs)


# ------------------------------------------------------------------------------------------
# identify


def _report_evidence(path):
    """A fit report (``tsjax fit … --report``) as what `fitting.identify` reads from a fit."""
    existing_file(path, "--report")
    with open(path, encoding="utf-8") as f:
        try:
            d = json.load(f)
        except json.JSONDecodeError as e:
            raise CLIError(f"--report {path!r}: not JSON ({e})") from None
    if not isinstance(d, dict) or not isinstance(d.get("params"), dict):
        raise CLIError(f"--report {path!r}: not a tsjax fit report (no 'params')")
    return SimpleNamespace(params=d["params"], uncertainty=d.get("uncertainty") or {},
                           kind=d.get("kind"), sign=d.get("sign"),
                           high_order=bool(d.get("high_order", False)),
                           fitted=tuple(d.get("fitted") or ()))


_EVIDENCE_FLAGS = (
    ("lower_bound_nm", "lower_bound_nm"), ("birefringence", "birefringence"),
    ("birefringence_sigma", "birefringence_sigma"),
    ("birefringence_thickness_nm", "birefringence_thickness_nm"),
    ("birefringence_thickness_sigma_nm", "birefringence_thickness_sigma_nm"),
    ("n_mean", "n_mean"), ("n_mean_sigma", "n_mean_sigma"), ("tilt_deg", "tilt_deg"),
    ("tilt_sigma_deg", "tilt_sigma_deg"),
)


def _command_line_evidence(args):
    """The values given on the command line as `fitting.Evidence` dicts: one grain per
    ``--retardation-nm`` value; the other measurements go with the first grain (or make
    one of their own)."""
    first = {field: getattr(args, attr) for attr, field in _EVIDENCE_FLAGS
             if getattr(args, attr) is not None}
    grains = []
    for i, r in enumerate(args.retardation_nm or ()):
        g = dict(retardation_nm=r)
        if args.retardation_sigma_nm is not None:
            g["retardation_sigma_nm"] = args.retardation_sigma_nm
        grains.append(dict(g, **first) if i == 0 else g)
    if not grains and first:
        if args.retardation_sigma_nm is not None and "lower_bound_nm" in first:
            first["retardation_sigma_nm"] = args.retardation_sigma_nm
        grains.append(first)
    if len(args.retardation_nm or ()) > 1 and args.tilt_deg is not None:
        raise CLIError("--tilt-deg goes with one --retardation-nm (one figure), not several")
    return grains


def run_identify(args) -> int:
    if args.json:
        writable_path(args.json, "--json")
    if args.thickness_sigma_um is not None and args.thickness_um is None:
        raise CLIError("--thickness-sigma-um goes with --thickness-um")
    evidence = [_report_evidence(p) for p in args.report or ()]
    evidence += _command_line_evidence(args)
    if args.two_v_sigma_deg is not None and args.two_v_deg is None:
        raise CLIError("--two-v-sigma-deg goes with --two-v-deg")
    if args.two_v_deg is not None and args.two_v_deg > 90:
        raise CLIError(f"--two-v-deg: the acute 2V must be in [0, 90], got {args.two_v_deg:g}")
    if args.two_e_sigma_deg is not None and args.two_e_deg is None:
        raise CLIError("--two-e-sigma-deg goes with --two-e-deg")
    if args.two_e_deg is not None and args.two_e_deg > 180:
        raise CLIError(f"--two-e-deg: 2E must be in [0, 180], got {args.two_e_deg:g}")
    pleochroic = None if args.pleochroic is None else args.pleochroic == "yes"
    if (not evidence and args.sign is None and args.two_v_deg is None
            and args.two_e_deg is None and pleochroic is None):
        raise CLIError("give a fit report (--report fit.json) or measured values "
                       "(--retardation-nm, --birefringence, ...)")
    import fitting

    two_v = None if args.two_v_deg is None else (args.two_v_deg, args.two_v_sigma_deg or 0.0)
    two_e = None if args.two_e_deg is None else (args.two_e_deg, args.two_e_sigma_deg or 0.0)
    if not evidence:  # a sign, a 2V, a 2E or the pleochroism alone
        if pleochroic is not None and args.sign is None and two_v is None and two_e is None:
            raise CLIError("--pleochroic: give it with a measurement (a report, a "
                           "retardation, a sign, ...): alone it cannot rank the minerals")
        if args.sign is not None:
            evidence = [dict(sign=args.sign)]
        elif two_v is not None:
            evidence, two_v = [dict(two_v_deg=two_v[0], two_v_sigma_deg=two_v[1])], None
        else:
            evidence, two_e = [dict(two_e_deg=two_e[0], two_e_sigma_deg=two_e[1])], None
    thickness = args.thickness_um
    if thickness is not None and args.thickness_sigma_um is not None:
        thickness = (thickness, args.thickness_sigma_um)
    result = fitting.identify(*evidence, thickness_um=thickness, sign=args.sign,
                              two_v_deg=two_v, two_e_deg=two_e, pleochroic=pleochroic,
                              minerals=args.minerals)
    print(f"thickness: {result.thickness}")
    print(result.table(args.top))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(dict(result.to_dict(), tsjax_version=version()), f, indent=2)
            f.write("\n")
        print(f"wrote {args.json}")
    return 0


# ------------------------------------------------------------------------------------------
# parsers

FIT_EPILOG = """\
Each fit writes a JSON report (parameters in API units, their standard errors, the
solver's status and message, the runner-up basins, notes) and a PNG of target, fit and
residual, and prints a summary. `tsjax identify --report` reads the report.

examples:
  tsjax fit conoscopic figure.png --mineral calcite --report fit.json --plot fit.png
  tsjax fit orthoscopic g0.png g22.png g45.png g67.png --stage 0 22.5 45 67.5 \\
      --plate-images p0.png p22.png p45.png p67.png --mask grain.png
"""

CONOSCOPIC_EPILOG = """\
The figure's aperture circle, polariser frame and melatope are read off the image, then
the tilt and azimuth of the optic axis (+x right, +y up), the thickness (material known)
or d*|n_e - n_o| and a mean index (unknown), the polariser angle, blur, gains, vignetting
and background are fitted. With --accessory gypsum and no --mineral the optic sign is
decided by fitting both signs.

examples:
  tsjax fit conoscopic figure.png --mineral calcite --report fit.json --plot fit.png
  tsjax fit conoscopic figure.jpg --accessory gypsum --thickness-um 30 --report fit.json
  tsjax fit conoscopic figure.tif --page 2 --fix centre_x=120 --fix centre_y=118 \\
      --fix radius_px=100 --mineral quartz
"""

ORTHOSCOPIC_EPILOG = """\
One grain in N images at stage angles (--stage, one per image), each between crossed
polars or with a plate: --accessory (one value, or one per image) or --plate-images with
their own --plate-stage (default: the same angles as --stage). --mask picks the grain's
pixels (white in the mask), one mask or one per image; without it each image's mean
colour is fitted. Fitted: the retardation and slow direction (with --mineral and
--thickness-um: the c-axis tilt and azimuth), the plate's retardation, stray light.

examples:
  tsjax fit orthoscopic g0.png g22.png g45.png g67.png --stage 0 22.5 45 67.5 \\
      --plate-images p0.png p22.png p45.png p67.png --mask grain.png
  tsjax fit orthoscopic a.png b.png c.png d.png --stage 0 30 60 90 \\
      --accessory none none gypsum gypsum --mineral quartz --thickness-um 30
"""

IDENTIFY_EPILOG = """\
Candidate minerals of tsjax's data ranked by posterior probability (a uniform prior):
from fit reports (several reports are several grains of one phase) and/or values given
here. Several --retardation-nm values are several grains; the other measurements go with
the first. The thickness is 30 +- 3 um unless given or in the evidence.

examples:
  tsjax identify --report grain1.json --report grain2.json --thickness-um 30
  tsjax identify --retardation-nm 550 820 --retardation-sigma-nm 5 --sign +
  tsjax identify --birefringence 0.172 --birefringence-sigma 0.002 --sign - --top 5
"""


def _add_fit_common(p, *, conoscopic):
    s = p.add_argument_group("specimen")
    s.add_argument("--mineral", metavar="NAME",
                   help="the material, if known (a tsjax mineral name)")
    s.add_argument("--thickness-um", type=positive_float, metavar="D",
                   help="the section's thickness, if known")
    if conoscopic:
        s.add_argument("--n-o", type=finite_float, metavar="N",
                       help="ordinary index, constant over the spectrum (with --n-e, for a "
                            "crystal not in the mineral list, e.g. alpha-BBO)")
        s.add_argument("--n-e", type=finite_float, metavar="N", help="extraordinary index")
    m = p.add_argument_group("microscope and camera")
    m.add_argument("--polarizer-deg", type=finite_float, metavar="DEG",
                   default=None if conoscopic else 0.0,
                   help=("the polariser's direction in the image, if known (else fitted)"
                         if conoscopic else "the polariser's direction"))
    m.add_argument("--mounting", choices=("standard", "none"),
                   default="standard" if conoscopic else "none",
                   help="a mounted section or a bare crystal")
    m.add_argument("--colour", choices=("gains", "matrix"), default="gains",
                   help="the camera's colour model (solved in closed form)")
    m.add_argument("--illuminant", default="D65", help="the lamp (as for render)")
    m.add_argument("--linear", action="store_true",
                   help="the images hold linear light (raw camera data), not sRGB")
    f = p.add_argument_group("fit")
    f.add_argument("--wavelength-bins", type=positive_int,
                   default=30 if conoscopic else 80, metavar="L",
                   help="wavelength samples of the model")
    f.add_argument("--max-steps", type=positive_int, default=50 if conoscopic else 200,
                   metavar="N", help="Levenberg-Marquardt steps per basin")
    o = p.add_argument_group("output")
    o.add_argument("--report", default="fit.json", metavar="JSON", help="the JSON report")
    o.add_argument("--plot", default="fit.png", metavar="PNG",
                   help="target, fit and residual")
    add_progress_options(p)
    add_cache_options(p)
    return m, f


def register(sub) -> None:
    # fit -------------------------------------------------------------------------------
    fit = sub.add_parser("fit", help="fit a conoscopic figure or an orthoscopic stack",
                         description="Fit a micrograph: a conoscopic interference figure,\n"
                                     "or one grain at several stage angles.",
                         epilog=FIT_EPILOG)
    kinds = fit.add_subparsers(dest="kind", required=True, metavar="KIND")

    c = kinds.add_parser("conoscopic", help="one interference figure",
                         description="Fit a conoscopic interference figure: the optic "
                                     "axis' tilt and azimuth,\nthe thickness or "
                                     "d*|n_e - n_o|, the photograph's geometry and "
                                     "colour.", epilog=CONOSCOPIC_EPILOG)
    c.add_argument("image", metavar="IMAGE", help="PNG, JPEG or TIFF of the figure")
    c.add_argument("--page", type=nonnegative_int, help="the page of a multi-page TIFF")
    c.add_argument("--mask", metavar="MASK", help="region of interest (white), same size")
    c.add_argument("--na", type=positive_float, default=0.85,
                   help="the conoscope's numerical aperture (the aperture circle's edge)")
    c.add_argument("--accessory", choices=FIT_ACCESSORIES, default="none",
                   help="the plate in the tube (gypsum: the optic sign is fitted)")
    c.add_argument("--crystal", choices=("uniaxial", "biaxial", "auto"),
                   help="the model fitted (default: the mineral's kind, uniaxial without "
                        "one); auto: both, and the figure decides")
    c.add_argument("--aperture", choices=("auto", "visible", "outside"), default="auto",
                   help="where the aperture's rim is: detected, in view, or outside the "
                        "frame (the axis then at the frame's centre)")
    m, f = _add_fit_common(c, conoscopic=True)
    m.add_argument("--camera", choices=("auto", "simple", "rich"), default="auto",
                   help="the camera model: gains and blur (simple), plus a colour matrix "
                        "and tone curves (rich), or the rich one where the simple one "
                        "leaves structured residuals (auto)")
    m.add_argument("--gamma", action="store_true", help="fit a tone curve")
    m.add_argument("--no-background", dest="background", action="store_false",
                   help="no background (stray light) level")
    m.add_argument("--no-vignetting", dest="vignetting", action="store_false",
                   help="no radial fall-off")
    f.add_argument("--robust", choices=("huber", "cauchy"), help="a robust loss")
    f.add_argument("--fix", action="append", metavar="NAME=VALUE",
                   help="hold a value instead of fitting it: "
                        + ", ".join(CONOSCOPIC_FIXED) + " (repeat the flag)")
    c.set_defaults(run=run_fit_conoscopic)

    o = kinds.add_parser("orthoscopic", help="one grain at several stage angles",
                         description="Fit one grain seen in several orthoscopic images "
                                     "(stage turned,\nplate in or out): retardation, slow "
                                     "direction, c-axis where possible.",
                         epilog=ORTHOSCOPIC_EPILOG)
    o.add_argument("images", nargs="+", metavar="IMAGE", help="the images (PNG, JPEG, TIFF)")
    o.add_argument("--stage", type=finite_float, nargs="+", required=True, metavar="DEG",
                   help="the stage angle of each IMAGE")
    o.add_argument("--accessory", choices=FIT_ACCESSORIES, nargs="+", metavar="PLATE",
                   help="none, gypsum or mica: one for all IMAGEs or one per IMAGE "
                        "(default none)")
    o.add_argument("--plate-images", nargs="+", metavar="IMAGE",
                   help="more images, taken with --plate in")
    o.add_argument("--plate-stage", type=finite_float, nargs="+", metavar="DEG",
                   help="their stage angles (default: --stage's)")
    o.add_argument("--plate", choices=FIT_ACCESSORIES[1:], default="gypsum",
                   help="the plate of --plate-images")
    o.add_argument("--mask", nargs="+", metavar="MASK",
                   help="the grain's pixels (white): one mask or one per image")
    o.add_argument("--sign", choices=("+", "-"), help="the optic sign, if known")
    m, f = _add_fit_common(o, conoscopic=False)
    m.add_argument("--analyzer-deg", type=finite_float, default=90.0, metavar="DEG",
                   help="the analyser's direction")
    f.add_argument("--no-fit-plate", dest="fit_plate", action="store_false",
                   help="hold the plate at its nominal retardation")
    f.add_argument("--no-stray-light", dest="stray_light", action="store_false",
                   help="no stray light")
    f.add_argument("--max-retardation-nm", type=positive_float, default=8000.0,
                   metavar="NM", help="the largest retardation searched")
    o.set_defaults(run=run_fit_orthoscopic)

    # identify --------------------------------------------------------------------------
    i = sub.add_parser("identify", help="rank candidate minerals from fits or values",
                       description="Rank the minerals of tsjax's data by how well they "
                                   "explain what was measured.", epilog=IDENTIFY_EPILOG)
    i.add_argument("--report", action="append", metavar="JSON",
                   help="a report of 'tsjax fit' (repeat for several grains)")
    e = i.add_argument_group("measured values")
    e.add_argument("--retardation-nm", type=nonnegative_float, nargs="+", metavar="NM",
                   help="apparent retardation(s) d*|n_e(t) - n_o|, one per grain")
    e.add_argument("--retardation-sigma-nm", type=nonnegative_float, metavar="NM",
                   help="their standard error")
    e.add_argument("--lower-bound-nm", type=nonnegative_float, metavar="NM",
                   help="high-order white: the retardation exceeds this")
    e.add_argument("--birefringence", type=nonnegative_float, metavar="DN",
                   help="the true |n_e - n_o|")
    e.add_argument("--birefringence-sigma", type=nonnegative_float, metavar="S",
                   help="its standard error (without it only a floor of 1e-4: a value "
                        "given to 2 decimals then matches nothing well)")
    e.add_argument("--birefringence-thickness-nm", type=nonnegative_float, metavar="NM",
                   help="d*|n_e - n_o| (a conoscopic figure of an unknown material)")
    e.add_argument("--birefringence-thickness-sigma-nm", type=nonnegative_float,
                   metavar="NM")
    e.add_argument("--n-mean", type=positive_float, metavar="N",
                   help="the mean index (n_o + n_e)/2")
    e.add_argument("--n-mean-sigma", type=nonnegative_float, metavar="S")
    e.add_argument("--tilt-deg", type=nonnegative_float, metavar="T",
                   help="the optic axis' tilt, if known (a conoscopic figure)")
    e.add_argument("--tilt-sigma-deg", type=nonnegative_float, metavar="S")
    e.add_argument("--sign", choices=("+", "-"), help="the measured optic sign")
    e.add_argument("--two-v-deg", type=nonnegative_float, metavar="V",
                   help="the acute optic angle 2V in degrees, 0-90 (0: a uniaxial figure)")
    e.add_argument("--two-v-sigma-deg", type=nonnegative_float, metavar="S",
                   help="its standard error (a floor of 2 degrees is always added)")
    e.add_argument("--two-e-deg", type=nonnegative_float, metavar="E",
                   help="the apparent optic angle 2E in air in degrees, 0-180 (sin E = "
                        "n_beta sin V: a figure measures it without the mean index)")
    e.add_argument("--two-e-sigma-deg", type=nonnegative_float, metavar="S",
                   help="its standard error (a floor of 2 degrees is always added)")
    e.add_argument("--pleochroic", choices=("yes", "no"),
                   help="whether the grains change colour in plane-polarised light as the "
                        "stage turns")
    e.add_argument("--thickness-um", type=positive_float, metavar="D",
                   help="the section's thickness (overrides the reports')")
    e.add_argument("--thickness-sigma-um", type=nonnegative_float, metavar="S",
                   help="its uncertainty")
    i.add_argument("--minerals", type=names_list, metavar="NAME,NAME,...",
                   help="the candidates (default: every species in tsjax's data, uniaxial, "
                        "biaxial and isotropic)")
    i.add_argument("--top", type=positive_int, default=10, metavar="N",
                   help="rows of the table")
    i.add_argument("--json", metavar="JSON", help="also write the ranking as JSON")
    add_cache_options(i)
    i.set_defaults(run=run_identify)


__all__ = ["register", "run_fit_conoscopic", "run_fit_orthoscopic", "run_identify"]
