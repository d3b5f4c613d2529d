"""JAX's persistent compilation cache: where tsjax keeps it (one folder per kind of CPU),
turning it on, and turning it on by default when tsjax is first used (`tsjax.__init__`);
and the compiler options of the hot kernels (`kernel_options`).

Only JAX's public configuration is used: ``jax.config`` for the settings and
`jax.experimental.compilation_cache.compilation_cache.reset_cache` (JAX's documented
module for the cache) so that new settings take effect after a program has compiled.
"""

from __future__ import annotations

import hashlib
import os
import platform

import jax

__all__ = ["enable_compilation_cache", "kernel_options"]

_CACHE_ENV = "TSJAX_CACHE_DIR"
_NO_CACHE_ENV = "TSJAX_NO_CACHE"
_MIN_COMPILE_TIME_S = 0.5


def kernel_options(wide_vectors: bool = True, fusion_emitters: bool = False) -> dict | None:
    """``compiler_options`` for a hot kernel: a program that runs for a long time each
    call (the render's trace, a fit's Jacobian and start costs, the map's batches). None
    off CPU.

    - XLA's full optimisation (``xla_backend_optimization_level`` 3, its default, and
      LLVM's expensive passes), whatever ``jax_disable_most_optimizations`` says: that
      switch is for programs whose optimisation costs more than it saves (a test suite's
      thousands of small ones), and a kernel unoptimised runs ~10 × slower (the render's
      trace on 2 cores: 0.05 → 0.54 s a batch).
    - ``wide_vectors``: LLVM prefers 512-bit vectors. XLA's default of 256 leaves half of
      an AVX-512 unit idle, and the ray kernels are arithmetic-bound (1.4–1.6 × faster
      here, benchmarks/; where the CPU has no AVX-512 the widest legal width is used).
      ``TSJAX_NO_WIDE_VECTORS=1`` in the environment turns it off.
    - ``fusion_emitters``: XLA's CPU backend emits its fusions through its newer MLIR
      emitters (``xla_cpu_use_fusion_emitters``, XLA's default in jax 0.10) or, when
      False, through its classic loop emitters. Measured on 2 cores (jax 0.10.2): the
      render's trace runs 4 × faster with the new ones (a 128² conoscopic batch of 2.6 M
      rays 0.05 against 0.21 s, orthoscopic 256² 0.20 against 0.82 s; compiled in the
      same time), so it asks for them; the fits' programs (a conoscopic fit's Jacobians,
      the map's batch and camera terms) compile ~⅓ faster with the classic ones and run
      as fast: a calcite figure's fit with the test suite's switches, compilation
      included, 29 → 21 s, then 3.0 s either way; three map tests cold 111 → 88 s, warm
      51 → 47 s; without the suite's switches (the fits' benchmark under ``benchmarks/``,
      ``--conoscopic 20``, an empty cache) the first fit 27.0 → 25.1 s, then 2.1–2.2 s a
      fit either way, with the same errors.

    JAX takes compiler options only at the top level: a kernel inside a transformation
    (grad, an outer jit) compiles with its caller's."""
    if jax.default_backend() != "cpu":
        return None
    options = {"xla_backend_optimization_level": 3, "xla_llvm_disable_expensive_passes": False,
               "xla_cpu_use_fusion_emitters": fusion_emitters}
    if wide_vectors and not os.environ.get("TSJAX_NO_WIDE_VECTORS"):
        options["xla_cpu_prefer_vector_width"] = 512
    return options


def _machine_tag() -> str:
    """A short tag of this machine's CPU (architecture and instruction-set flags): XLA's
    CPU programs are compiled for the host's features, and JAX's cache key does not hold
    them, so a cache directory shared between different machines (a home directory on a
    cluster) keeps one folder per kind of CPU."""
    flags = ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith(("flags", "Features")):
                    flags = line
                    break
    except OSError:
        flags = platform.processor()
    digest = hashlib.sha1(flags.encode()).hexdigest()[:8]
    return f"{platform.machine() or 'cpu'}-{digest}"


def _default_cache_dir() -> str:
    env = os.environ.get(_CACHE_ENV)
    if env:
        return env
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "tsjax", "jax", _machine_tag())


def enable_compilation_cache(path=None, min_compile_time_secs: float = _MIN_COMPILE_TIME_S):
    """Turn on JAX's persistent compilation cache, so that a new process reuses the
    programs an earlier one compiled (a render's first call: seconds → a fraction).

    tsjax calls this when it is first used (its first name looked up, or ``import tsjax``
    itself where JAX is imported already) unless the user chose otherwise: it leaves JAX
    alone when ``jax_compilation_cache_dir`` is already set (by ``jax.config.update`` or
    the ``JAX_COMPILATION_CACHE_DIR`` variable), when the cache is disabled
    (``jax_enable_compilation_cache`` false), and when ``TSJAX_NO_CACHE=1`` or
    ``TSJAX_CACHE_DIR=""`` is set in the environment. Called by the user it always acts.
    To turn the cache off later, ``jax.config.update("jax_enable_compilation_cache",
    False)``.

    Arguments:
        path: the cache directory. Default: ``$TSJAX_CACHE_DIR`` if set, else
            ``$XDG_CACHE_HOME/tsjax/jax/<cpu>`` (``~/.cache/tsjax/jax/<cpu>``), where
            ``<cpu>`` tags the processor's architecture and instruction set (compiled CPU
            programs are specific to it). The directory grows with every new program;
            delete it to reclaim the space.
        min_compile_time_secs: programs that compile faster than this are not stored
            (JAX's ``jax_persistent_cache_min_compile_time_secs``, whose default is 1 s).

    Returns:
        The directory used.

    Raises:
        OSError: when the directory cannot be created or written.
    """
    path = os.fspath(_default_cache_dir() if path is None else path)
    os.makedirs(path, exist_ok=True)
    if not os.access(path, os.W_OK | os.X_OK):
        raise PermissionError(f"path: the compilation cache {path!r} is not writable")
    jax.config.update("jax_enable_compilation_cache", True)
    jax.config.update("jax_compilation_cache_dir", path)
    jax.config.update("jax_persistent_cache_min_compile_time_secs",
                      float(min_compile_time_secs))
    # JAX sets its cache up once, at the first compilation, from the settings of that
    # moment: a cache already set up (a program compiled before) is set up again
    try:
        from jax.experimental.compilation_cache import compilation_cache

        compilation_cache.reset_cache()
    except (ImportError, AttributeError):  # pragma: no cover - JAX moved its public module
        pass
    return path


def _enable_compilation_cache_on_import():
    """`enable_compilation_cache` with the user's settings respected (see there); any
    failure leaves JAX's cache as it was. Returns the directory, or None."""
    if os.environ.get(_NO_CACHE_ENV, "").strip() not in ("", "0"):
        return None
    if os.environ.get(_CACHE_ENV) == "":
        return None
    if (jax.config.jax_compilation_cache_dir or os.environ.get("JAX_COMPILATION_CACHE_DIR")
            or not jax.config.jax_enable_compilation_cache):
        return None
    min_time = jax.config.jax_persistent_cache_min_compile_time_secs
    if "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS" not in os.environ:
        min_time = min(min_time, _MIN_COMPILE_TIME_S)
    try:
        return enable_compilation_cache(min_compile_time_secs=min_time)
    except OSError:
        return None

