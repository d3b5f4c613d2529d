"""C-axis maps of whole sections (`fitting.fit_orthoscopic_map`): accuracy and speed
(prints figures; not a test).

    python benchmarks/fabric.py [--size 200] [--grains 120] [--quick]

Synthetic sections (`tsjax.voronoi_section`) of quartz (30 µm) and ice (250 µm), each
with three prescribed fabrics — a point maximum, a girdle, a random fabric — are rendered
with the Monte Carlo sampler (the fit's physics is the quadrature of the plane waves)
through the standard mounting at 8 settings, the fabric analyser's way: crossed polars
turned together to 0, 22.5, 45, 67.5° at normal incidence, and four oblique beams
(kx, ky) of 0.15 (8.6° in air) from ±x and ±y with the polars at 22.5° and 67.5°. Each
image is degraded by a camera (`fitting.degrade`: gains (0.9, 1, 1.15), 1 % noise, a
random mis-registration of up to ±0.3 px), fitted, segmented, and compared with the
truth grain by grain:

- the c-axis error: the angle between the fitted and the true axis (lines), per grain
  (each true grain matched to the fitted grain that covers most of it);
- the dip: in grains whose tilt is 10–80°, the fraction where the dip was resolved and
  right (the fitted line nearer the true one than its mirror);
- the fabric: the orientation tensor's eigenvalues (area-weighted) against the truth's.

Then the time of a 1000 × 1000, 8-image stack (the quartz stack tiled) on this machine,
on one JAX CPU device and on two (``--xla_force_host_platform_device_count=2``, a
subprocess), fit and segmentation.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

# benchmarks/fitting.py would shadow the fitting package: keep this folder off the path
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]

SETTINGS = [dict(polarizer_deg=p) for p in (0.0, 22.5, 45.0, 67.5)] + [
    dict(polarizer_deg=p, illumination=k) for p, k in (
        (22.5, (0.15, 0.0)), (67.5, (0.0, 0.15)), (22.5, (-0.15, 0.0)), (67.5, (0.0, -0.15)))]


def fabric_axes(kind, n, rng):
    """(n, 3) lower-hemisphere c-axes of a prescribed fabric."""
    if kind == "point":  # a point maximum plunging 55° towards trend 30°, 12° spread
        mean = np.array([np.sin(np.deg2rad(30)) * np.cos(np.deg2rad(55)),
                         np.cos(np.deg2rad(30)) * np.cos(np.deg2rad(55)),
                         -np.sin(np.deg2rad(55))])
        v = mean + rng.normal(0, np.deg2rad(12), (n, 3))
    elif kind == "girdle":  # a great circle normal to trend 120°, plunge 20°, 8° scatter
        pole = np.array([np.sin(np.deg2rad(120)) * np.cos(np.deg2rad(20)),
                         np.cos(np.deg2rad(120)) * np.cos(np.deg2rad(20)),
                         -np.sin(np.deg2rad(20))])
        a = np.cross(pole, [0.0, 0.0, 1.0])
        a /= np.linalg.norm(a)
        b = np.cross(pole, a)
        ang = rng.uniform(0, 2 * np.pi, n)
        v = np.cos(ang)[:, None] * a + np.sin(ang)[:, None] * b
        v = v + rng.normal(0, np.deg2rad(8), (n, 3))
    else:
        v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return np.where(v[:, 2:3] > 0, -v, v)


def tilt_azimuth(c_low):
    up = -c_low
    return np.rad2deg(np.arccos(np.clip(up[:, 2], -1, 1))), np.rad2deg(
        np.arctan2(up[:, 1], up[:, 0]))


def render_stack(material, thickness, axes, size, width_um, seed):
    import jax

    import fitting
    import tsjax

    tilt, az = tilt_azimuth(axes)
    section = tsjax.voronoi_section(tsjax.mineral(material), len(axes), width_um,
                                    jax.random.key(seed), (size, size), thickness,
                                    c_axes=(tilt, az))
    rng = np.random.default_rng(seed)
    images = []
    for i, s in enumerate(SETTINGS):
        scope = tsjax.Microscope(section, field_of_view_um=width_um,
                                 analyzer_deg=s["polarizer_deg"] + 90.0, **s)
        img = tsjax.render(scope, shape=(size, size), n_rays=size * size * 40 * 6,
                           key=jax.random.key(100 * seed + i))
        images.append(fitting.degrade(np.asarray(img.linear_rgb), seed=seed * 10 + i,
                                      gains=(0.9, 1.0, 1.15), noise=0.01,
                                      shift_px=tuple(rng.uniform(-0.3, 0.3, 2))))
    return np.stack(images), np.asarray(section.labels)


def axial_angle(a, b):
    return np.rad2deg(np.arccos(np.clip(np.abs(np.sum(a * b, -1)), 0, 1)))


def evaluate(material, thickness, kind, size, n_grains, seed):
    import fitting

    rng = np.random.default_rng(seed)
    axes = fabric_axes(kind, n_grains, rng)
    t0 = time.perf_counter()
    stack, truth_labels = render_stack(material, thickness, axes, size, 10.0 * size, seed)
    t_render = time.perf_counter() - t0
    kw = dict(polarizer_deg=[s["polarizer_deg"] for s in SETTINGS],
              illumination=[s.get("illumination") for s in SETTINGS])
    t0 = time.perf_counter()
    omap = fitting.fit_orthoscopic_map(stack, material=material, thickness_um=thickness,
                                       pixel_um=10.0, **kw)
    grains = omap.segment()
    t_fit = time.perf_counter() - t0
    errors, dips, sizes, fitted_axes = [], [], [], []
    for g in range(n_grains):
        inside = truth_labels == g
        if inside.sum() < 30:
            continue
        lab = grains.labels[inside]
        lab = lab[lab >= 0]
        if lab.size == 0:
            continue
        k = np.bincount(lab).argmax()
        c = grains.c_axis[k]
        errors.append(axial_angle(c, axes[g]))
        tilt = tilt_azimuth(axes[g:g + 1])[0][0]
        if 10 <= tilt <= 80:
            mirror = axes[g] * np.array([-1.0, -1.0, 1.0])
            dips.append(bool(grains.dip_resolved[k]) and
                        axial_angle(c, axes[g]) < axial_angle(c, mirror))
        sizes.append(inside.sum())
        fitted_axes.append(c)
    sizes = np.asarray(sizes, float)
    true_t = fitting.orientation_tensor(
        np.stack([axes[g] for g in range(n_grains) if (truth_labels == g).sum() >= 30]),
        weights=sizes)
    fit_t = fitting.orientation_tensor(np.stack(fitted_axes), weights=sizes)
    return dict(errors=np.asarray(errors), dips=np.asarray(dips),
                eig=np.abs(true_t.eigenvalues - fit_t.eigenvalues).max(),
                true_eig=true_t.eigenvalues, fit_eig=fit_t.eigenvalues,
                t_render=t_render, t_fit=t_fit, n_found=len(grains))


TIMING_CHILD = r"""
import sys, time, numpy as np, jax, fitting
stack = np.load(sys.argv[1])
kw = dict(polarizer_deg=[0, 22.5, 45, 67.5, 22.5, 67.5, 22.5, 67.5],
          illumination=[None] * 4 + [(0.15, 0), (0, 0.15), (-0.15, 0), (0, -0.15)],
          material="quartz", thickness_um=30.0)
t0 = time.perf_counter()
fitting.fit_orthoscopic_map(stack, **kw, progress=False).segment()  # compile, first run
first = time.perf_counter() - t0
t0 = time.perf_counter()
omap = fitting.fit_orthoscopic_map(stack, **kw, progress=False)
t1 = time.perf_counter()
grains = omap.segment()
t2 = time.perf_counter()
print(f"{len(jax.devices())} {t1 - t0:.2f} {t2 - t1:.2f} {len(grains)} {first:.2f}")
"""


def timing(stack, devices):
    import tempfile

    path = os.path.join(tempfile.mkdtemp(), "stack.npy")
    reps = int(np.ceil(1000 / stack.shape[1]))
    big = np.tile(stack, (1, reps, reps, 1))[:, :1000, :1000]
    np.save(path, big.astype(np.float32))
    env = dict(os.environ)
    if devices > 1:
        env["XLA_FLAGS"] = (env.get("XLA_FLAGS", "") +
                            f" --xla_force_host_platform_device_count={devices}")
    out = subprocess.run([sys.executable, "-c", TIMING_CHILD, path], env=env,
                         capture_output=True, text=True, check=True)
    n, fit, seg, g, first = out.stdout.split()
    return int(n), float(fit), float(seg), int(g), float(first)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=200, help="image side, pixels")
    parser.add_argument("--grains", type=int, default=120)
    parser.add_argument("--quick", action="store_true", help="quartz, point fabric only")
    parser.add_argument("--check", action="store_true",
                        help="assert the targets: median c-axis error ≤ 1°, dip right in "
                             "≥ 98 %% of the grains, a 1000² stack in ≤ 30 s")
    args = parser.parse_args(argv)
    # ice's indices are tabulated at 589 nm only (constant in the visible): that warning,
    # and nothing else, is expected
    import tsjax

    warnings.filterwarnings("ignore", category=tsjax.ValidRangeWarning)
    cases = [("quartz", 30.0), ("ice", 250.0)]
    kinds = ["point", "girdle", "random"]
    if args.quick:
        cases, kinds = cases[:1], kinds[:1]
    print(f"{args.size}² px, {args.grains} grains, 8 images (4 normal, 4 oblique), MC "
          f"render, gains + 1 % noise + ±0.3 px mis-registration")
    print(f"{'section':>8} {'fabric':>7} {'median°':>8} {'p90°':>6} {'dip ok':>7} "
          f"{'|ΔS|max':>8} {'S (truth)':>20} {'S (fit)':>20} {'fit s':>6}")
    all_err, all_dip = [], []
    for seed, (material, thickness) in enumerate(cases):
        for j, kind in enumerate(kinds):
            r = evaluate(material, thickness, kind, args.size, args.grains, 1 + 3 * seed + j)
            all_err.append(r["errors"])
            all_dip.append(r["dips"])
            fmt = lambda s: "(" + ", ".join(f"{v:.3f}" for v in s) + ")"
            print(f"{material:>8} {kind:>7} {np.median(r['errors']):8.3f} "
                  f"{np.percentile(r['errors'], 90):6.2f} {r['dips'].mean():7.1%} "
                  f"{r['eig']:8.4f} {fmt(r['true_eig']):>20} {fmt(r['fit_eig']):>20} "
                  f"{r['t_fit']:6.1f}")
    err, dip = np.concatenate(all_err), np.concatenate(all_dip)
    print(f"all: median c-axis error {np.median(err):.3f}° (target ≤ 1°), p90 "
          f"{np.percentile(err, 90):.2f}°, dip resolved and right in {dip.mean():.1%} of "
          f"{dip.size} grains with tilt 10–80° (target ≥ 98 %)")
    bad = []
    if np.median(err) > 1.0:
        bad.append(f"median c-axis error {np.median(err):.3f}° > 1°")
    if dip.mean() < 0.98:
        bad.append(f"dip right in {dip.mean():.1%} < 98 %")
    stack, _ = render_stack("quartz", 30.0, fabric_axes("random", 60, np.random.default_rng(0)),
                            200, 2000.0, 0)
    for devices in (1, 2):
        n, fit, seg, g, first = timing(stack, devices)
        print(f"1000 × 1000 × 8 stack, {n} CPU device(s): fit {fit:.1f} s + segment "
              f"{seg:.1f} s = {fit + seg:.1f} s ({g} grains; target ≤ 30 s); the first run "
              f"in a fresh process, compiling: {first:.1f} s")
        if fit + seg > 30.0:
            bad.append(f"1000² stack on {n} device(s): {fit + seg:.1f} s > 30 s")
    if args.check:
        assert not bad, "fabric: " + "; ".join(bad)
        print("fabric: every target met")


if __name__ == "__main__":
    main()
