"""Fit targets as users have them: PNG, JPEG and TIFF files, or arrays, read into
linear-light RGB.

Every reader returns float32 numpy arrays in [0, 1], shape (H, W, 3) for one image and
(N, H, W, 3) for a stack, in *linear light*: the camera's encoded values decoded with the
IEC 61966-2-1 (sRGB) inverse transfer function, taken from colour-science, unless
``linear=True`` says the data are already linear (raw camera data, a tsjax render's linear
RGB). The rules, for files and arrays alike:

- integers are scaled by their dtype's maximum (uint8 / 255, uint16 / 65535; bool is 0/1);
  signed integers must not be negative;
- floats are taken as already in [0, 1]; values outside it, NaN and inf raise (nothing is
  clipped: a value out of range is a sign of data that are not what they seem);
- grey images are replicated to three channels; an alpha channel is dropped (the colour
  channels are kept as stored: the pixel's own colour for straight alpha — PNG's, and a
  TIFF's unassociated alpha — and the colour composited over black for premultiplied);
- an image whose values are all equal (all black, all white, one grey everywhere) carries
  nothing to fit and raises. An image of one uniform *colour* is accepted: a plate's
  interference colour is a fit target in its own right.

Files are recognised by their content, not their name: TIFFs (classic and BigTIFF) are read
with tifffile, everything else with Pillow.
"""

from __future__ import annotations

import os
import pathlib
import warnings

import numpy as np

__all__ = ["load_image", "load_stack"]

_TIFF_MAGIC = (b"II*\x00", b"MM\x00*", b"II+\x00", b"MM\x00+")
_ARRAY_SHAPES = "(H, W), (H, W, 1), (H, W, 3) or (H, W, 4)"


def load_image(path_or_array, *, linear: bool = False, page: int | None = None,
               white_level=None) -> np.ndarray:
    """One image as float32 linear-light RGB, shape (H, W, 3), values in [0, 1].

    Args:
        path_or_array: a file path (``str`` or ``pathlib.Path``) of a PNG, JPEG or TIFF
            (8- or 16-bit; grey, grey + alpha, RGB or RGBA; any other format Pillow reads
            under the same rules), or an array of shape (H, W) (grey), (H, W, 1),
            (H, W, 3) (RGB) or (H, W, 4) (RGBA) — numpy, JAX, or anything
            ``numpy.asarray`` takes.
        linear: the values are already linear light (raw camera data): skip the sRGB
            decoding. Default ``False``: the values are sRGB-encoded, as in nearly every
            PNG and JPEG, and are decoded.
        page: which page of a multi-page TIFF (0-based; a TIFF's pages are its
            full-resolution images — reduced-resolution thumbnails and pyramid levels are
            skipped), or which frame of a multi-frame Pillow file. A multi-page TIFF
            *without* ``page`` raises, because its pages are usually a stack (focus, stage
            angles, or channels stored as pages) and the first alone is rarely what is
            meant: pass ``page`` or use :func:`load_stack`. Other formats default to their
            first frame (a camera JPEG's extra frames are previews).
        white_level: the integer value of full scale: None (the dtype's maximum: 255,
            65535), an integer (a 12-bit camera writing into 16-bit files: 4095), or
            ``"auto"``: the smallest of 2¹⁰ − 1, 2¹² − 1, 2¹⁴ − 1 and the dtype's maximum
            that no pixel exceeds. Values above it raise.

    A JPEG's EXIF orientation (phones and cameras store a turned picture that way) is
    applied, as a viewer shows the picture.

    Returns:
        float32 array (H, W, 3) in [0, 1], linear light, a new array (never a view of the
        input).

    Raises:
        ValueError: naming ``path_or_array`` (and the path) for a missing or unreadable
            file, an unsupported colour mode, a wrong shape (e.g. (H, W, 2), or a 4-D
            stack: use :func:`load_stack`), an empty or constant image, NaN or inf,
            negative integers or floats outside [0, 1]; naming ``page`` for a page out of
            range, a page given with an array, or a multi-page TIFF without one.

    A 16-bit RGB(A) PNG keeps all 16 bits (Pillow alone would keep 8). A 12-bit camera
    that writes into 16-bit containers gives values up to 4095: without ``white_level``
    its images come out dark (by a constant factor for linear data, which a fit's
    exposure absorbs; not for sRGB-encoded ones).
    """
    linear = _check_linear(linear)
    if _is_path(path_or_array):
        where = f"path_or_array ('{path_or_array}')"
        (raw,) = _read_file(path_or_array, where, page=page, every_page=False)
    else:
        if page is not None:
            raise ValueError(f"page applies to files only; got page={page!r} with an array")
        where = "path_or_array"
        a = _as_numeric_array(path_or_array, where)
        if a.ndim == 4:
            raise ValueError(
                f"{where} must have shape {_ARRAY_SHAPES}; got a 4-D array of shape "
                f"{a.shape}: a stack of images goes to load_stack"
            )
        raw = _array_channels(a, where)
    rgb = _to_linear_rgb(raw, where, linear, _white_level(white_level, raw))
    _check_not_constant(rgb, where)
    return rgb


def _white_level(white_level, raw):
    """The full-scale integer value of ``raw`` (None: its dtype's maximum)."""
    if white_level is None or raw.dtype.kind not in "iu":
        if white_level is not None and raw.dtype.kind not in "iu":
            raise ValueError(f"white_level applies to integer images; got {raw.dtype} data")
        return None
    top = int(np.iinfo(raw.dtype).max)
    peak = int(raw.max())
    if isinstance(white_level, str):
        if white_level != "auto":
            raise ValueError(f"white_level must be None, an integer or 'auto'; got "
                             f"{white_level!r}")
        return next(v for v in (2**10 - 1, 2**12 - 1, 2**14 - 1, top) if v >= peak)
    if isinstance(white_level, (bool, np.bool_)) or not isinstance(
            white_level, (int, np.integer)) or not 0 < white_level <= top:
        raise ValueError(f"white_level must be an integer in 1..{top} for {raw.dtype} "
                         f"data, None or 'auto'; got {white_level!r}")
    if peak > white_level:
        raise ValueError(f"white_level={white_level} is below the image's largest value "
                         f"({peak}): nothing is clipped")
    return int(white_level)


def load_stack(path_or_arrays, *, linear: bool = False, white_level=None) -> np.ndarray:
    """A stack of images (a focus or stage-rotation series) as float32 linear-light RGB,
    shape (N, H, W, 3), values in [0, 1].

    Args:
        path_or_arrays: one of
            - a file path: every page of a (multi-page) TIFF, reduced-resolution pages
              skipped, or every frame of a multi-frame Pillow file (a one-page file gives
              N = 1);
            - a list or tuple of paths and/or arrays, one image each, read as by
              :func:`load_image` (a multi-page TIFF in the list raises: give its pages
              with ``load_image(path, page=k)``);
            - a 4-D array (N, H, W, C), C in 1, 3, 4.
        linear: as in :func:`load_image`.
        white_level: as in :func:`load_image`, one for the whole stack (``"auto"`` reads
            it off the largest value of any image, so that the images keep their
            relative brightness); integer images of one dtype only.

    All images must have the same height and width. Single frames may be constant (a
    frame at extinction can be all black); the stack as a whole may not.

    Raises:
        ValueError: naming ``path_or_arrays`` (with the index of the offending image) under
            :func:`load_image`'s rules, for an empty list, a 3-D array (ambiguous between
            one RGB image and a grey stack: pass a list, or add a channel axis), or images
            of different sizes.
    """
    linear = _check_linear(linear)
    name = "path_or_arrays"
    if _is_path(path_or_arrays):
        where = f"{name} ('{path_or_arrays}')"
        raws = _read_file(path_or_arrays, where, page=None, every_page=True)
        wheres = [f"{where} page {k}" for k in range(len(raws))]
    elif isinstance(path_or_arrays, (list, tuple)):
        if not path_or_arrays:
            raise ValueError(f"{name} is an empty list: a stack needs at least one image")
        raws, wheres = [], []
        for k, item in enumerate(path_or_arrays):
            if _is_path(item):
                where = f"{name}[{k}] ('{item}')"
                (raw,) = _read_file(item, where, page=None, every_page=False)
            else:
                where = f"{name}[{k}]"
                raw = _array_channels(_as_numeric_array(item, where), where)
            raws.append(raw)
            wheres.append(where)
    else:
        a = _as_numeric_array(path_or_arrays, name)
        if a.ndim != 4:
            raise ValueError(
                f"{name} must be a path, a list of paths or arrays, or a 4-D array "
                f"(N, H, W, C); got an array of shape {a.shape}"
                + (" (one image? use load_image; a grey stack? add a channel axis)"
                   if a.ndim == 3 else "")
            )
        if a.shape[0] == 0:
            raise ValueError(f"{name} is empty (shape {a.shape})")
        raws = [_array_channels(a[k], f"{name}[{k}]") for k in range(a.shape[0])]
        wheres = [f"{name}[{k}]" for k in range(a.shape[0])]
    first = raws[0].shape[:2]
    for raw, where in zip(raws, wheres, strict=True):
        if raw.shape[:2] != first:
            raise ValueError(
                f"{name}: all images must have the same size; {wheres[0]} is "
                f"{first[0]} x {first[1]} px but {where} is {raw.shape[0]} x {raw.shape[1]} px"
            )
    level = None
    if white_level is not None:
        dtypes = {raw.dtype for raw in raws}
        if len(dtypes) != 1:
            raise ValueError(f"white_level: the images of {name} have different dtypes "
                             f"({', '.join(sorted(map(str, dtypes)))}); give one per load")
        # the stack's peak, in its dtype: one full scale for every image
        level = _white_level(white_level, np.array([raw.max() for raw in raws],
                                                   dtype=raws[0].dtype))
    stack = np.stack(
        [_to_linear_rgb(raw, where, linear, level)
         for raw, where in zip(raws, wheres, strict=True)]
    )
    _check_not_constant(stack, name)
    return stack


# --------------------------------------------------------------------------- arrays


def _check_linear(linear):
    if not isinstance(linear, (bool, np.bool_)):
        raise ValueError(f"linear must be True or False; got {linear!r}")
    return bool(linear)


def _is_path(x) -> bool:
    return isinstance(x, (str, os.PathLike))


def _as_numeric_array(x, where) -> np.ndarray:
    try:
        a = np.asarray(x)
    except (ValueError, TypeError) as err:  # ragged nested lists, odd objects
        raise ValueError(f"{where} is not a path or an array: {err}") from err
    if a.dtype.kind not in "biuf":
        raise ValueError(
            f"{where} must be a path or a numeric array; got {type(x).__name__} "
            f"with dtype {a.dtype}"
        )
    return a


def _array_channels(a: np.ndarray, where: str) -> np.ndarray:
    """(H, W, C) with C = 1 (grey) or 3 (RGB) of an array image; alpha dropped."""
    if a.ndim == 2:
        a = a[:, :, None]
    elif not (a.ndim == 3 and a.shape[-1] in (1, 3, 4)):
        hint = ""
        if a.ndim == 3 and a.shape[0] in (1, 3, 4):
            hint = " (channels first? move the channel axis last)"
        elif a.ndim == 3 and a.shape[-1] == 2:
            hint = " (two channels are neither grey nor RGB)"
        raise ValueError(f"{where} must have shape {_ARRAY_SHAPES}; got {a.shape}{hint}")
    if a.size == 0:
        raise ValueError(f"{where} is empty (shape {a.shape})")
    return a[:, :, :3] if a.shape[-1] == 4 else a


def _to_linear_rgb(raw: np.ndarray, where: str, linear: bool, white_level=None) -> np.ndarray:
    """(H, W, 3) float32 linear light of a raw (H, W, C) image, C in 1, 3, under the
    module's scaling rules (integers over ``white_level``, default their dtype's
    maximum)."""
    import colour

    def decode(x):
        return x if linear else colour.cctf_decoding(x, function="sRGB")

    kind = raw.dtype.kind
    if white_level is not None:
        out = decode(raw / float(white_level)).astype(np.float32)
    elif kind == "b" or raw.dtype in (np.uint8, np.uint16):
        top = 1 if kind == "b" else np.iinfo(raw.dtype).max
        lut = decode(np.arange(top + 1, dtype=np.float64) / top).astype(np.float32)
        out = lut[raw.view(np.uint8) if kind == "b" else raw]  # a bool index would mask
    elif kind in "iu":
        if kind == "i" and raw.min() < 0:
            raise ValueError(
                f"{where} has negative values (min {raw.min()}); integer images must be "
                f">= 0 (they are scaled by the dtype's maximum, {np.iinfo(raw.dtype).max})"
            )
        out = decode(raw / float(np.iinfo(raw.dtype).max)).astype(np.float32)
    else:
        x = raw.astype(np.float64)
        if not np.all(np.isfinite(x)):
            raise ValueError(f"{where} contains NaN or inf")
        lo, hi = float(x.min()), float(x.max())
        if lo < 0.0 or hi > 1.0:
            raise ValueError(
                f"{where}: float images must lie in [0, 1] (they are not clipped); got "
                f"values in [{lo:.6g}, {hi:.6g}]. Scale them first (integers are scaled "
                "by their dtype's maximum)"
            )
        out = decode(x).astype(np.float32)
    if out.shape[-1] == 1:
        out = np.repeat(out, 3, axis=-1)
    return np.ascontiguousarray(out)


def _check_not_constant(x: np.ndarray, where: str) -> None:
    if np.all(x == x.flat[0]):
        raise ValueError(
            f"{where} is constant (every pixel and channel is {float(x.flat[0]):.6g} in "
            "linear light): an image with no variation carries no information to fit"
        )


# --------------------------------------------------------------------------- files


def _read_file(path, where: str, *, page, every_page: bool) -> list[np.ndarray]:
    """Raw (H, W, C) arrays, C in 1, 3, of one page (``page``) or all pages of a file."""
    if page is not None and (isinstance(page, (bool, np.bool_))
                             or not isinstance(page, (int, np.integer))):
        raise ValueError(f"page must be a non-negative integer or None; got {page!r}")
    p = pathlib.Path(path)
    if not p.exists():
        raise ValueError(f"{where}: no such file: '{p}'")
    if p.is_dir():
        raise ValueError(f"{where}: '{p}' is a directory, not an image file")
    try:
        with open(p, "rb") as f:
            head = f.read(4)
    except OSError as err:
        raise ValueError(f"{where}: cannot read '{p}': {err}") from err
    if head in _TIFF_MAGIC:
        return _read_tiff(p, where, page=page, every_page=every_page)
    return _read_pillow(p, where, page=page, every_page=every_page)


def _check_page(page, n: int, where: str, what: str) -> None:
    if not 0 <= page < n:
        raise ValueError(f"page={page} is out of range: {where} has {n} {what}(s)")


def _read_tiff(p: pathlib.Path, where: str, *, page, every_page) -> list[np.ndarray]:
    import tifffile

    try:
        tif = tifffile.TiffFile(p)
    except Exception as err:  # noqa: BLE001 - any failure to parse is an unreadable file
        raise ValueError(f"{where}: cannot read '{p}' as a TIFF: {err}") from err
    with tif:
        pages = [pg for pg in tif.pages if not getattr(pg, "is_reduced", False)]
        if not pages:
            raise ValueError(f"{where}: cannot read '{p}' as a TIFF: no readable page")
        if every_page:
            chosen = range(len(pages))
        elif page is None:
            if len(pages) > 1:
                raise ValueError(
                    f"{where} is a multi-page TIFF ({len(pages)} pages): choose one with "
                    "page=k, or read them all with load_stack"
                )
            chosen = [0]
        else:
            _check_page(page, len(pages), where, "page")
            chosen = [int(page)]
        out = []
        for k in chosen:
            try:
                a = pages[k].asarray()
            except Exception as err:  # noqa: BLE001
                raise ValueError(f"{where}: cannot decode page {k} of '{p}': {err}") from err
            out.append(_tiff_page(pages[k], a, f"{where} page {k}" if len(pages) > 1 else where))
        return out


def _tiff_page(pg, a: np.ndarray, where: str) -> np.ndarray:
    """(H, W, C) raw array, C in 1, 3, of one decoded TIFF page."""
    from tifffile import PHOTOMETRIC

    axes = pg.axes
    if "S" in axes and axes.index("S") == 0 and a.ndim == 3:  # planar: samples first
        a = np.moveaxis(a, 0, -1)
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3 or a.dtype.kind not in "biuf":
        raise ValueError(
            f"{where}: a TIFF page of shape {a.shape} (axes {axes}, dtype {a.dtype}) is not "
            "a grey or colour image"
        )
    photometric = pg.photometric
    if photometric == PHOTOMETRIC.PALETTE:
        cmap = np.asarray(pg.colormap)  # (3, 2**bits), 16-bit
        return np.moveaxis(cmap[:, a[:, :, 0].astype(np.intp)], 0, -1).astype(np.uint16)
    if photometric in (PHOTOMETRIC.MINISBLACK, PHOTOMETRIC.MINISWHITE):
        a = a[:, :, :1]  # a second sample is alpha
        if photometric == PHOTOMETRIC.MINISWHITE:  # 0 is white
            if a.dtype.kind == "b":
                a = ~a
            elif a.dtype.kind == "u":
                a = np.iinfo(a.dtype).max - a
            else:
                raise ValueError(f"{where}: a min-is-white TIFF of {a.dtype} is not supported")
        return a
    if photometric in (PHOTOMETRIC.RGB, PHOTOMETRIC.YCBCR) and a.shape[-1] >= 3:
        return a[:, :, :3]  # tifffile decodes YCbCr (JPEG-compressed) to RGB
    raise ValueError(
        f"{where}: TIFF photometric interpretation {photometric.name} with "
        f"{a.shape[-1]} sample(s) is not supported (use grey, RGB or RGBA)"
    )


def _read_pillow(p: pathlib.Path, where: str, *, page, every_page) -> list[np.ndarray]:
    from PIL import Image

    try:
        im = Image.open(p)
    except Exception as err:  # noqa: BLE001 - UnidentifiedImageError, truncated headers, ...
        raise ValueError(f"{where}: cannot read '{p}' as an image: {err}") from err
    with im:
        n = getattr(im, "n_frames", 1)
        if every_page:
            chosen = range(n)
        else:
            chosen = [0 if page is None else int(page)]
            _check_page(chosen[0], n, where, "frame")
        out = []
        for k in chosen:
            here = f"{where} frame {k}" if n > 1 else where
            try:
                if n > 1:
                    im.seek(k)
                rawmode = _tile_rawmode(im)  # before load(), which clears the tile
                im.load()
            except Exception as err:  # noqa: BLE001 - truncated or corrupt data
                raise ValueError(f"{here}: cannot decode '{p}': {err}") from err
            frame = _pillow_frame(im, rawmode, p, here, single=n == 1)
            out.append(_exif_oriented(im, frame))
        return out


def _pillow_frame(im, rawmode, p: pathlib.Path, where: str, *, single: bool) -> np.ndarray:
    """(H, W, C) raw array, C in 1, 3, of Pillow's current (loaded) frame."""
    mode = im.mode
    if im.format == "PNG" and rawmode in ("RGB;16B", "RGBA;16B", "LA;16B"):
        if single:
            try:
                return _png16(p, rawmode)
            except Exception:  # noqa: BLE001 - the 16-bit path leans on Pillow's internals
                pass
        warnings.warn(
            f"{where}: this 16-bit PNG is read at 8 bits per channel (Pillow's limit); "
            "save it as a 16-bit TIFF to keep all 16", UserWarning, stacklevel=5,
        )
    a = np.asarray(im)
    if mode in ("1", "L", "F") or mode.startswith("I;16"):
        return a.astype(a.dtype.newbyteorder("="))[:, :, None]
    if mode == "I":  # Pillow before 10 opened 16-bit grey PNGs as 32-bit "I"
        return (a.astype(np.uint16) if im.format == "PNG" else a)[:, :, None]
    if mode in ("LA", "La"):
        return a[:, :, :1]
    if mode in ("RGB", "RGBA", "RGBa", "RGBX"):
        return a[:, :, :3]
    if mode in ("P", "PA"):
        return np.asarray(im.convert("RGBA"))[:, :, :3]
    if mode == "YCbCr":
        return np.asarray(im.convert("RGB"))
    raise ValueError(
        f"{where}: '{p}' has colour mode {mode}, which is not supported (use grey, RGB "
        "or RGBA)"
    )


def _exif_oriented(im, frame: np.ndarray) -> np.ndarray:
    """``frame`` (H, W, C) turned as the image's EXIF orientation says (a phone's or a
    camera's picture taken on its side), as `PIL.ImageOps.exif_transpose` does."""
    try:
        orientation = im.getexif().get(0x0112, 1)
    except Exception:  # noqa: BLE001 - unreadable EXIF: no orientation
        return frame
    ops = {2: lambda a: a[:, ::-1],                      # mirrored left-right
           3: lambda a: a[::-1, ::-1],                   # turned 180°
           4: lambda a: a[::-1],                         # mirrored top-bottom
           5: lambda a: a.swapaxes(0, 1),                # transposed
           6: lambda a: np.rot90(a, -1),                 # turned 90° clockwise to view
           7: lambda a: a.swapaxes(0, 1)[::-1, ::-1],    # transversed
           8: lambda a: np.rot90(a, 1)}                  # turned 90° anticlockwise
    op = ops.get(int(orientation))
    return frame if op is None else np.ascontiguousarray(op(frame))


def _tile_rawmode(im):
    tile = getattr(im, "tile", None)
    if not tile:
        return None
    args = tile[0][3]
    return args if isinstance(args, str) else (args[0] if args else None)


def _png16(p: pathlib.Path, rawmode: str) -> np.ndarray:
    """All 16 bits of a 16-bit grey + alpha, RGB or RGBA PNG.

    Pillow keeps the high byte of each 16-bit sample. Its PNG decoder unfilters the raw
    rows by the pixel size of the raw mode, and its little-endian unpacker takes the byte a
    little-endian sample keeps high, which in PNG's big-endian data is the low byte: decoding
    once more with "RGB;16L" (or, for grey + alpha, as 8-bit RGBA: the same 4 bytes a
    pixel) gives the low bytes."""
    from PIL import Image

    with Image.open(p) as im:
        hi = np.asarray(im)
    with Image.open(p) as im:
        t = im.tile[0]
        new = "RGBA" if rawmode == "LA;16B" else rawmode.replace(";16B", ";16L")
        im.tile = [t._replace(args=new) if hasattr(t, "_replace") else (*t[:3], new)]
        lo = np.asarray(im)
    if rawmode == "LA;16B":
        if not np.array_equal(lo[:, :, 0], hi[:, :, 0]):
            raise RuntimeError("inconsistent 16-bit decode")
        grey = lo[:, :, 0].astype(np.uint16) << 8 | lo[:, :, 1]
        return grey[:, :, None]
    return (hi[:, :, :3].astype(np.uint16) << 8) | lo[:, :, :3]
