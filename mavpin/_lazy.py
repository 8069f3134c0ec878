"""Lazy package exports (PEP 562): names imported from their module on first use."""
from __future__ import annotations

from importlib import import_module


def lazy_exports(package: str, table: dict[str, str], eager: list[str]):
    """``(__getattr__, __dir__)`` for ``package`` whose names in ``table`` (name → module,
    relative to the package) are imported on first access; ``eager``: the names already defined."""

    def __getattr__(name):
        if name not in table:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(import_module(table[name], package), name)

    def __dir__():
        return sorted(set(eager) | set(table))

    return __getattr__, __dir__
