"""Biaxial interference figures, in converging light (NA 0.85, mounted section).

    python examples/biaxial_figures.py [--output docs/biaxial_figures.png]

A muscovite-like crystal (n_α 1.560, n_β 1.594, n_γ 1.599: optically negative, 2V_x ≈
40°), 30 µm thick: the acute-bisectrix figure (X normal to the section, the optic axes in
the x–z plane) with the axial plane along the polariser — a cross whose bar along the
axial plane is narrow — and with the stage turned 45°, where the cross opens into two
hyperbolic isogyres through the melatopes (marked, at sin E = n_β sin V in air); then an
optic-axis figure (one optic axis normal to the section) at 45°: one curved isogyre
through the centre (marked), the isochromes closed around it. Last, the same
acute-bisectrix section 250 µm thick: closed rings around each melatope, then a
figure-of-eight ring (the lemniscate) around both, then ovals around the whole figure.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _figures import Figure, panel, save

import tsjax


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default="docs/biaxial_figures.png")
    parser.add_argument("--size", type=int, default=160)
    args = parser.parse_args()
    mica = tsjax.BiaxialMaterial(1.560, 1.594, 1.599, name="muscovite-like")
    two_vx = 180.0 - float(mica.two_v_deg(589.3))
    vx = np.deg2rad(two_vx / 2)
    # X normal to the section, Z along x, Y along y (columns X, Y, Z; det +1)
    acute = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    # an optic axis normal: turn the acute-bisectrix section by V_x about y
    c, s = np.cos(vx), np.sin(vx)
    turn = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    axis_normal = turn @ acute
    n_beta = float(mica.n_beta(589.3))
    sin_e = n_beta * np.sin(vx)  # Mallard: the melatopes in air
    scenes = [
        ("acute bisectrix, 30 µm, stage 0°", acute, 30.0, 0.0),
        ("acute bisectrix, stage 45°", acute, 30.0, 45.0),
        ("optic axis normal, stage 45°", axis_normal, 30.0, 45.0),
        ("acute bisectrix, 250 µm, stage 45°", acute, 250.0, 45.0),
    ]
    na = 0.85
    fig = Figure(figsize=(10, 2.9), dpi=110)
    for k, (title, r, d, stage) in enumerate(scenes):
        plate = tsjax.Plate(mica, d, orientation=r)
        scope = tsjax.Microscope(plate, mode="conoscopic", na=na, stage_deg=stage)
        t0 = time.perf_counter()
        img = tsjax.render(scope, shape=(args.size, args.size), sampler=tsjax.Quadrature(2, 2))
        img.spectrum.block_until_ready()
        print(f"{title}: {time.perf_counter() - t0:.1f} s")
        ax = fig.add_subplot(1, len(scenes), k + 1)
        panel(ax, img, title, extent=(-1, 1, -1, 1))
        if k == 2:
            ax.plot(0.0, 0.0, "+", color="w", ms=8)
        if k in (1, 3):
            a = np.deg2rad(stage)
            for sign in (1, -1):
                ax.plot(sign * sin_e / na * np.cos(a), sign * sin_e / na * np.sin(a), "+",
                        color="w", ms=8)
    save(fig, args.output, f" (2V_x = {two_vx:.1f}°, melatopes at sin E = {sin_e:.3f})")


if __name__ == "__main__":
    main()
