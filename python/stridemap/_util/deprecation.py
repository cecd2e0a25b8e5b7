"""Names that moved when the package was arranged in rooms (docs/architecture.md), still reached at
their old place through a module ``__getattr__`` (PEP 562) that warns with a
``DeprecationWarning`` naming the new place.

Each table maps an old attribute name to ``"module"`` (the attribute was a module) or
``"module:name"``. The target is imported by name when the old name is first used, so
the generic rooms that keep such a table never import the studies their old names now
live in.
"""
import importlib
import warnings


def moved(public, table):
    """A module ``__getattr__`` for the module known to users as ``public``
    (``"stridemap.basin"``) whose old attributes ``table`` now lives elsewhere."""

    def __getattr__(name):
        target = table.get(name)
        if target is None:
            raise AttributeError(f"module {public!r} has no attribute {name!r}")
        module, _, attr = target.partition(":")
        new = f"{module}.{attr}" if attr else module
        warnings.warn(f"{public}.{name} moved to {new}; the old name will be removed",
                      DeprecationWarning, stacklevel=2)
        obj = importlib.import_module(module)
        return getattr(obj, attr) if attr else obj

    return __getattr__
