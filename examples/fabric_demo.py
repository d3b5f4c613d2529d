"""A c-axis map of a whole section: a quartzite with a point-maximum fabric, imaged the
fabric analyser's way and fitted, in one picture.

    python examples/fabric_demo.py [--output docs/fabric.png]

A 2 mm quartzite (`tsjax.voronoi_section`, 90 grains, 30 µm, c-axes clustered 12° about
a maximum plunging 55° towards 030°) is rendered by Monte Carlo through the standard
mounting at 8 settings: the crossed polars turned together to 0, 22.5, 45 and 67.5°, and
four oblique beams of 0.15 (8.6° in air) from ±x and ±y. A camera (gains, 1 % noise,
±0.3 px mis-registration) degrades each image; `fitting.fit_orthoscopic_map` fits every
pixel, `OrientationMap.segment` finds the grains. Top: two of the images, the true and
the fitted c-axis maps in CIP colours; bottom: the pole figures of the true and fitted
grains, and the per-grain errors.
"""

from __future__ import annotations

import argparse
import time
import warnings

import jax
import numpy as np
from _figures import Figure, panel, save

import fitting
import tsjax

SETTINGS = [dict(polarizer_deg=p) for p in (0.0, 22.5, 45.0, 67.5)] + [
    dict(polarizer_deg=p, illumination=k) for p, k in (
        (22.5, (0.15, 0.0)), (67.5, (0.0, 0.15)), (22.5, (-0.15, 0.0)), (67.5, (0.0, -0.15)))]


def point_maximum(n, rng, trend=30.0, plunge=55.0, spread=12.0):
    t, p = np.deg2rad(trend), np.deg2rad(plunge)
    mean = np.array([np.sin(t) * np.cos(p), np.cos(t) * np.cos(p), -np.sin(p)])
    v = mean + rng.normal(0, np.deg2rad(spread), (n, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return np.where(v[:, 2:3] > 0, -v, v)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default="docs/fabric.png")
    parser.add_argument("--size", type=int, default=200)
    args = parser.parse_args()
    warnings.simplefilter("ignore", tsjax.ValidRangeWarning)
    size, width = args.size, 2000.0
    rng = np.random.default_rng(3)
    axes = point_maximum(90, rng)
    up = -axes
    tilt = np.rad2deg(np.arccos(up[:, 2]))
    azimuth = np.rad2deg(np.arctan2(up[:, 1], up[:, 0]))
    section = tsjax.voronoi_section(tsjax.mineral("quartz"), len(axes), width,
                                    jax.random.key(5), (size, size), 30.0,
                                    c_axes=(tilt, azimuth))
    images, shown = [], []
    for i, s in enumerate(SETTINGS):
        scope = tsjax.Microscope(section, field_of_view_um=width,
                                 analyzer_deg=s["polarizer_deg"] + 90.0, **s)
        img = tsjax.render(scope, shape=(size, size), n_rays=size * size * 40 * 8,
                           key=jax.random.key(i))
        shown.append(img)
        images.append(fitting.degrade(np.asarray(img.linear_rgb), seed=i,
                                      gains=(0.9, 1.0, 1.15), noise=0.01,
                                      shift_px=tuple(rng.uniform(-0.3, 0.3, 2))))
    t0 = time.perf_counter()
    omap = fitting.fit_orthoscopic_map(
        np.stack(images), polarizer_deg=[s["polarizer_deg"] for s in SETTINGS],
        illumination=[s.get("illumination") for s in SETTINGS], material="quartz",
        thickness_um=30.0, pixel_um=width / size)
    grains = omap.segment()
    seconds = time.perf_counter() - t0

    labels = np.asarray(section.labels)
    errors = []
    for g in range(len(axes)):
        lab = grains.labels[labels == g]
        lab = lab[lab >= 0]
        if lab.size:
            c = grains.c_axis[np.bincount(lab).argmax()]
            errors.append(np.rad2deg(np.arccos(min(abs(float(c @ axes[g])), 1.0))))
    errors = np.asarray(errors)
    sizes = np.bincount(labels.reshape(-1), minlength=len(axes)).astype(float)
    truth, fit = (fitting.orientation_tensor(axes, weights=sizes), grains.fabric())

    from fitting.fabric._plot import _mplstereonet

    _mplstereonet()  # registers the stereonet projection (without its import warning)
    fig = Figure(figsize=(13.0, 6.6), dpi=100)
    grid = fig.add_gridspec(2, 4)
    panel(fig.add_subplot(grid[0, 0]), shown[1], "crossed polars at 22.5°", fontsize=9)
    panel(fig.add_subplot(grid[0, 1]), shown[5], "oblique beam from +y, polars at 67.5°",
          fontsize=9)
    extent = (0, width, 0, width)
    fitting.plot_c_axis_map(axes[labels], ax=fig.add_subplot(grid[0, 2]), legend=False,
                            extent_um=extent, title="true c-axes")
    omap.plot(ax=fig.add_subplot(grid[0, 3]), title="fitted c-axes (per pixel)")
    a = fig.add_subplot(grid[1, 0], projection="equal_area_stereonet")
    fitting.plot_pole_figure(axes, weights=sizes, ax=a, title="true grains")
    b = fig.add_subplot(grid[1, 1], projection="equal_area_stereonet")
    grains.plot_pole_figure(ax=b, title=f"fitted grains ({len(grains)})")
    ax = fig.add_subplot(grid[1, 2:])
    ax.hist(errors, bins=np.linspace(0, 3, 31), color="0.3")
    ax.set_xlabel("per-grain c-axis error (°)")
    ax.set_ylabel("grains")
    ax.set_title(f"median {np.median(errors):.2f}°; eigenvalues "
                 f"{', '.join(f'{v:.3f}' for v in fit.eigenvalues)} (truth "
                 f"{', '.join(f'{v:.3f}' for v in truth.eigenvalues)})",
                 fontsize=9)
    save(fig, args.output, f" (median error {np.median(errors):.2f}°; fit and segmentation "
                           f"{seconds:.1f} s, compilation included)")


if __name__ == "__main__":
    main()
