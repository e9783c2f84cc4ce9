"""Lazy imports of a package's public names (PEP 562)."""

import importlib


def lazy_exports(package, exports):
    """Returns ``(__getattr__, __dir__)`` for ``package`` that import each name on first use.

    Args:
        package: the package's ``__name__``, used in error messages.
        exports: dict from public name to the module that defines it.
    """

    def __getattr__(name):
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(module), name)

    def __dir__():
        return sorted(exports)

    return __getattr__, __dir__
