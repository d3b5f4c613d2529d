"""The semi-public tier of tsjax: what downstream libraries (the `tsjax` command's other
commands, inverse layers built on the forward model) may use beyond the public names,
with no stability promise — as `equinox.internal` is for diffrax. A name here may change
or go between releases without notice; users should stay with `tsjax`'s public names.

The command line, for a package that brings its own ``tsjax`` commands (an entry point
in the ``tsjax.commands`` group naming a ``register(subparsers)`` function; see
`tsjax.cli._main`):

- `CLIError`: a bad argument found while running: one line on stderr, exit status 2;
- argument types for ``type=``: `finite_float`, `positive_float`, `nonnegative_float`,
  `positive_int`, `nonnegative_int`, `names_list`;
- checks of paths: `existing_file`, `writable_path`;
- shared options: `add_cache_options`, `apply_cache_options` (before anything compiles),
  `add_progress_options`, `show_progress`, and `indices_material` (``--n-o``/``--n-e``);
- `Phases`: a progress bar over a command's phases; `command_line` (the command as typed)
  and `version` (the installed tsjax's), for reports.

These import nothing heavy: a command's parser is built without JAX.

For a package's ``__init__``: `lazy_names(package, table, before=None)`, the PEP 562
``__getattr__`` and ``__dir__`` that load each name of ``table`` on first use (as
`tsjax` and this module load theirs).

Colour, as tsjax computes it (loaded on first use; they import JAX):

- `bin_edges(n_bins)`: (n_bins + 1,) equal bins over 380–780 nm;
- `bin_weights(edges_nm, illuminant)`: the (L, 3) XYZ weights of those bins;
- `xyz_to_rgb_matrix()`: the (3, 3) XYZ → linear-sRGB matrix `xyz_to_linear_srgb` uses,
  as a NumPy array.

The optics (loaded on first use):

- `coherent_intensity(paths)`: ``|Σ_m a_m exp(2πi φ_m)|²`` of a `tsjax.Paths` (what
  `tsjax.wave_transmittance` takes of `tsjax.wave_paths`).

Compilation (loaded on first use):

- `kernel_options(wide_vectors=True, fusion_emitters=False)`: the ``compiler_options`` of a
  hot kernel (full optimisation whatever ``jax_disable_most_optimizations`` says; 512-bit
  vectors on CPU; XLA's new fusion emitters or its classic ones, whichever the kernel runs
  faster with), for a downstream library's programs that run long, as tsjax's render
  trace does.
"""

from typing import TYPE_CHECKING

from ._lazy import lazy_names
from .cli._main import (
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

if TYPE_CHECKING:  # for type checkers and readers; loaded by __getattr__ at run time
    from ._cache import kernel_options
    from .colour._cie import _xyz_to_rgb_matrix as xyz_to_rgb_matrix
    from .colour._cie import bin_edges, bin_weights
    from .optics._jones import coherent_intensity

# loaded on first use: name → (module, its name there)
_LAZY = {
    "bin_edges": ("tsjax.colour._cie", "bin_edges"),
    "bin_weights": ("tsjax.colour._cie", "bin_weights"),
    "xyz_to_rgb_matrix": ("tsjax.colour._cie", "_xyz_to_rgb_matrix"),
    "coherent_intensity": ("tsjax.optics._jones", "coherent_intensity"),
    "kernel_options": ("tsjax._cache", "kernel_options"),
}

__all__ = [
    "CLIError",
    "Phases",
    "add_cache_options",
    "add_progress_options",
    "apply_cache_options",
    "command_line",
    "existing_file",
    "finite_float",
    "indices_material",
    "names_list",
    "nonnegative_float",
    "nonnegative_int",
    "positive_float",
    "positive_int",
    "show_progress",
    "version",
    "writable_path",
    "lazy_names",
    "bin_edges",
    "bin_weights",
    "xyz_to_rgb_matrix",
    "coherent_intensity",
    "kernel_options",
]


def _first_use():
    """tsjax's first use (the compilation cache) before the colour tables load JAX; looked
    up when a name is first loaded, not at import (``tsjax`` may still be importing)."""
    import tsjax

    tsjax._first_use()


__getattr__, __dir__ = lazy_names(__name__, _LAZY, before=_first_use)
