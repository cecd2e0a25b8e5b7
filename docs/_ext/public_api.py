"""The public names of ``stridemap``, and the API pages that document them.

A *public name* is a name listed in ``stridemap.__all__`` or in the ``__all__`` of a public
module reached from it (a subpackage or module listed in an ``__all__``, recursively). The
modules are walked breadth first, so an object re-exported at several places is documented
once, at its shortest path (``stridemap.ReturnMap``, not ``stridemap.maps.ReturnMap``), and
the other places link to that page. ``tests/python/test_public_names.py`` keeps the record
of the names the package promises; ``tests/docs/test_api_pages.py`` checks both against the
built pages.
"""
import types
from collections import deque

import stridemap


def _is_module(obj):
    return isinstance(obj, types.ModuleType) and obj.__name__.split(".")[0] == "stridemap"


def walk():
    """The public modules and names.

    Returns
    -------
    modules : dict
        Canonical dotted path -> ``(module, names)``: every public module (each module
        object once, at its first path), with the ``__all__`` it lists.
    objects : dict
        Canonical dotted path -> object: every public name that is not a module, each
        object once (data by path and identity).
    aliases : dict
        Dotted path -> canonical path, for every public path (modules and names), the
        canonical ones mapping to themselves.
    """
    modules, objects, aliases = {}, {}, {}
    canonical_of = {}                       # key of an object -> its canonical path
    queue = deque([("stridemap", stridemap)])
    canonical_of[("module", id(stridemap))] = "stridemap"
    aliases["stridemap"] = "stridemap"
    while queue:
        path, module = queue.popleft()
        names = list(getattr(module, "__all__", []))
        modules[path] = (module, names)
        for name in names:
            obj = getattr(module, name)
            full = f"{path}.{name}"
            if _is_module(obj):
                key = ("module", id(obj))
            elif isinstance(obj, (type, types.FunctionType, types.BuiltinFunctionType)) or callable(obj):
                key = ("callable", id(obj))
            else:
                key = ("data", name, id(obj))
            if key in canonical_of:
                aliases[full] = canonical_of[key]
                continue
            canonical_of[key] = full
            aliases[full] = full
            if key[0] == "module":
                queue.append((full, obj))
            else:
                objects[full] = obj
    return modules, objects, aliases


def kind(obj):
    """The autodoc directive that documents ``obj``."""
    if isinstance(obj, type):
        return "class"
    if callable(obj):
        return "function"
    return "data"


def page_name(path):
    """The document name (relative to ``docs/``) of the API page of a canonical path."""
    return f"api/{path}"
