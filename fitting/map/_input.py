"""The stack of a map: images as one (N, H, W, 3) array, registered to the stage-0 frame."""

from __future__ import annotations

import jax
import numpy as np

from ..core._common import as_target


def _as_stack(images):
    """(N, H, W, 3) linear RGB as float64 numpy: float arrays are linear RGB in [0, 1];
    integer arrays and paths are sRGB-encoded files (`fitting.load_image`)."""
    if isinstance(images, (np.ndarray, jax.Array)) and np.ndim(images) == 4:
        images = list(np.asarray(images))
    if isinstance(images, str) or not isinstance(images, (list, tuple)) or not images:
        if isinstance(images, str):
            from ..core._image import load_stack
            return np.asarray(load_stack(images), float)
        raise ValueError("images must be an (N, H, W, 3) stack or a non-empty list of images")
    out = [as_target(img, f"images[{i}]", allow_constant=True) for i, img in enumerate(images)]
    shapes = {a.shape for a in out}
    if len(shapes) > 1:
        raise ValueError(f"images must all have one shape, got {sorted(shapes)}")
    return np.stack(out).astype(float)


def _register(stack, stage_deg):
    """Each image resampled (bilinear) into the stage-0 frame: the image at stage θ shows
    the specimen turned by θ about the field's centre (counter-clockwise, +y up), as
    `tsjax.Microscope` renders it. Returns the stack and its validity (N, H, W): pixels
    whose source lies outside an image are invalid there."""
    n, h, w, _ = stack.shape
    rows, cols = np.mgrid[0:h, 0:w].astype(float)
    x, y = cols + 0.5 - w / 2, h / 2 - rows - 0.5  # from the centre, pixel units, y up
    out = np.empty_like(stack)
    valid = np.empty((n, h, w), bool)
    for i, theta in enumerate(np.deg2rad(stage_deg)):
        c, s = np.cos(theta), np.sin(theta)
        xs, ys = c * x - s * y, s * x + c * y  # where the stage-0 point is seen
        cc, rr = xs + w / 2 - 0.5, h / 2 - ys - 0.5
        ok = (cc >= 0) & (cc <= w - 1) & (rr >= 0) & (rr <= h - 1)
        c0 = np.clip(np.floor(cc).astype(int), 0, max(w - 2, 0))
        r0 = np.clip(np.floor(rr).astype(int), 0, max(h - 2, 0))
        fc, fr = np.clip(cc - c0, 0, 1)[..., None], np.clip(rr - r0, 0, 1)[..., None]
        c1, r1 = np.minimum(c0 + 1, w - 1), np.minimum(r0 + 1, h - 1)
        img = stack[i]
        out[i] = ((1 - fr) * ((1 - fc) * img[r0, c0] + fc * img[r0, c1])
                  + fr * ((1 - fc) * img[r1, c0] + fc * img[r1, c1]))
        valid[i] = ok
    return out, valid
