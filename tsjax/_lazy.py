"""PEP 562 lazy names for a package's ``__init__`` (as SciPy and scikit-image load
lazily): each name is imported from its module on first use, so that importing the
package alone imports none of them. Imports nothing itself but `importlib` and `sys`.

Offered to other packages through `tsjax.internal.lazy_names`.
"""

import importlib
import sys

__all__ = ["lazy_names"]


def lazy_names(package, table, before=None):
    """``(__getattr__, __dir__)`` for the package named ``package`` (its ``__name__``).

    ``table`` maps each lazy name to where it is defined: ``"module"`` (the same name
    there), ``("module", "name there")``, or ``("module", None)`` for the module itself;
    modules relative to ``package`` (``".scene._specimen"``). ``before``, if given, is
    called before each first load (once a name is loaded it is a plain attribute of the
    package, found without ``__getattr__``). ``__dir__`` lists the package's attributes
    and its ``__all__``."""

    def __getattr__(name):
        where = table.get(name)
        if where is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module, attr = (where, name) if isinstance(where, str) else where
        if before is not None:
            before()
        value = importlib.import_module(module, package)
        if attr is not None:
            value = getattr(value, attr)
        setattr(sys.modules[package], name, value)  # found directly next time
        return value

    def __dir__():
        namespace = vars(sys.modules[package])
        return sorted(set(namespace) | set(namespace.get("__all__", ())))

    return __getattr__, __dir__
