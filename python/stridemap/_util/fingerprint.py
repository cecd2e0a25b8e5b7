"""Digests of what a sweep runs, for its store's fingerprint.

A resumed sweep must compute what the stored chunks computed, so a store keeps a
SHA-256 digest of every part of the computation and refuses a run whose digest
differs. A function is digested by what runs, not by its name:

- its code object (bytecode, constants, names; nested code objects such as inner
  functions and comprehensions recursively), its defaults and the values of its closure
  cells;
- every global it reads (the names its code loads from its module's namespace): a
  value by its content, a function or class of the user's code by its code again,
  recursively (a helper edited in the same module changes the digest), a module, or a
  function or class of an installed library, by its name.

The user's code is the module of the function digested (and ``__main__``, and any
function defined inside another, a lambda): edit a helper there, a constant it reads,
or a default, and the digest changes. Line numbers and file names do not count (moving
a function, or running it from another notebook session, keeps the digest).

Values are digested by content: numbers, strings, arrays (dtype, shape, bytes),
containers element by element (a set in an order independent of hashing), and other
objects through their pickle reduction (``__reduce_ex__``: the class, by code when it
is the user's, and the state), so a policy holding a gait or a lambda is digested
through what it holds. An object that does not pickle (a lock, an open file) counts by
its type only.
"""
import dis
import functools
import hashlib
import sys
import types

import numpy as np

__all__ = ["digest"]

#: Attributes of a class's namespace that are not its behaviour.
_CLASS_SKIP = {"__dict__", "__weakref__", "__module__", "__qualname__", "__doc__"}


def digest(obj):
    """The SHA-256 hex digest of ``obj``; a function, method, ``functools.partial`` or
    callable object makes its module the user's code (see the module's doc)."""
    walker = _Walker(_home_of(obj))
    try:
        walker.add(obj)
    except RecursionError:
        raise TypeError(f"cannot fingerprint {type(obj).__name__}: nested too deeply") from None
    return walker.h.hexdigest()


def _home_of(obj):
    """The modules whose functions and classes count by their code."""
    home = {"__main__"}
    target = obj
    while isinstance(target, (types.MethodType, functools.partial)):
        target = target.__func__ if isinstance(target, types.MethodType) else target.func
    if not isinstance(target, (types.FunctionType, type)) and callable(target):
        target = type(target)
    module = getattr(target, "__module__", None)
    if isinstance(module, str) and not _library(module):
        home.add(module)
    return home


def _library(module):
    """Whether ``module`` is stridemap's own or the standard library's (never the user's)."""
    top = module.split(".")[0]
    return top == "stridemap" or top in getattr(sys, "stdlib_module_names", ()) or top == "builtins"


class _Walker:
    """One digest: a hash fed with tagged, length-prefixed records."""

    def __init__(self, home):
        self.h = hashlib.sha256()
        self.home = home
        self.seen = {}    # id -> order of first visit: a shared or cyclic reference
        self.alive = []   # the objects visited, kept alive so that their ids stay unique

    def put(self, tag, data=b""):
        if isinstance(data, str):
            data = data.encode("utf-8", "surrogatepass")
        self.h.update(tag.encode() + b"\0" + len(data).to_bytes(8, "little") + data)

    def _memo(self, obj):
        """True if ``obj`` was visited already (recorded as a reference)."""
        i = self.seen.get(id(obj))
        if i is not None:
            self.put("ref", str(i))
            return True
        self.seen[id(obj)] = len(self.seen)
        self.alive.append(obj)
        return False

    def add(self, obj):
        if obj is None or obj is Ellipsis or obj is NotImplemented:
            self.put("const", repr(obj))
        elif isinstance(obj, (bool, int, float, complex)) and type(obj) in (bool, int, float, complex):
            self.put(type(obj).__name__, repr(obj))
        elif type(obj) is str:
            self.put("str", obj)
        elif type(obj) in (bytes, bytearray):
            self.put("bytes", bytes(obj))
        elif isinstance(obj, np.generic):
            self.put("np." + obj.dtype.str, obj.tobytes() if obj.dtype.kind != "O" else repr(obj))
        elif self._memo(obj):
            return
        elif isinstance(obj, np.ndarray):
            self._array(obj)
        elif type(obj) in (tuple, list):
            self.put(type(obj).__name__, str(len(obj)))
            for v in obj:
                self.add(v)
        elif type(obj) is dict:
            self.put("dict", str(len(obj)))
            for k, v in obj.items():
                self.add(k)
                self.add(v)
        elif type(obj) in (set, frozenset):
            self.put(type(obj).__name__, ",".join(sorted(_Walker(self.home).digest_of(v) for v in obj)))
        elif isinstance(obj, types.ModuleType):
            self.put("module", obj.__name__)
        elif isinstance(obj, types.CodeType):
            self._code(obj)
        elif isinstance(obj, types.FunctionType):
            self._function(obj)
        elif isinstance(obj, types.MethodType):
            self.put("method")
            self.add(obj.__func__)
            self.add(obj.__self__)
        elif isinstance(obj, functools.partial):
            self.put("partial")
            self.add(obj.func)
            self.add(obj.args)
            self.add(obj.keywords)
        elif isinstance(obj, type):
            self._class(obj)
        elif isinstance(obj, (types.BuiltinFunctionType, types.MethodWrapperType, types.WrapperDescriptorType,
                              types.MethodDescriptorType, types.ClassMethodDescriptorType)):
            self.put("builtin", f"{getattr(obj, '__module__', None)}.{getattr(obj, '__qualname__', obj)}")
            owner = getattr(obj, "__self__", None)
            if owner is not None and not isinstance(owner, (types.ModuleType, type)):
                self.add(owner)
        elif isinstance(obj, (staticmethod, classmethod)):
            self.put(type(obj).__name__)
            self.add(obj.__func__)
        elif isinstance(obj, property):
            self.put("property")
            for f in (obj.fget, obj.fset, obj.fdel):
                self.add(f)
        elif isinstance(obj, types.CellType):
            try:
                value = obj.cell_contents
            except ValueError:
                self.put("empty cell")
            else:
                self.put("cell")
                self.add(value)
        else:
            self._object(obj)

    def digest_of(self, obj):
        self.add(obj)
        return self.h.hexdigest()

    def _array(self, a):
        self.put("ndarray", f"{a.dtype.str} {a.shape}")
        if a.dtype.kind == "O":
            for v in a.ravel():
                self.add(v)
        else:
            self.put("data", np.ascontiguousarray(a).tobytes())

    def _user(self, obj):
        """Whether a function or class counts by its code: the user's module, or one
        defined inside a function (not importable by name)."""
        module = getattr(obj, "__module__", None)
        qualname = getattr(obj, "__qualname__", "")
        return module in self.home or module is None or "<locals>" in qualname or "<lambda>" in qualname

    def _code(self, co):
        self.put("code", co.co_name)
        self.put("shape", f"{co.co_argcount} {co.co_posonlyargcount} {co.co_kwonlyargcount} {co.co_flags}")
        self.put("bytecode", co.co_code)
        self.put("exceptions", getattr(co, "co_exceptiontable", b""))
        for name in ("co_names", "co_varnames", "co_freevars", "co_cellvars"):
            self.put(name, "\0".join(getattr(co, name)))
        self.put("consts", str(len(co.co_consts)))
        for c in co.co_consts:
            self.add(c)

    def _function(self, f):
        name = f"{f.__module__}.{f.__qualname__}"
        if not self._user(f):
            self.put("function-ref", name)
            return
        self.put("function", name)
        self._code(f.__code__)
        self.add(f.__defaults__)
        self.add(f.__kwdefaults__)
        self.add(tuple(f.__closure__ or ()))
        namespace = f.__globals__
        for g in _global_names(f.__code__):
            if g in namespace:
                self.put("global", g)
                self.add(namespace[g])

    def _class(self, cls):
        name = f"{cls.__module__}.{cls.__qualname__}"
        if not self._user(cls):
            self.put("class-ref", name)
            return
        self.put("class", name)
        self.add(cls.__bases__)
        for k in sorted(vars(cls)):
            if k not in _CLASS_SKIP:
                self.put("attribute", k)
                self.add(vars(cls)[k])

    def _object(self, obj):
        try:
            rv = obj.__reduce_ex__(4)
        except Exception:  # does not pickle: counted by its type
            self.put("opaque", f"{type(obj).__module__}.{type(obj).__qualname__}")
            return
        if isinstance(rv, str):   # a global by name (e.g. an enum member, a singleton)
            self.put("global-object", f"{type(obj).__module__}.{rv}")
            return
        self.put("object")
        self.add(type(obj))
        self.add(rv[0])
        for part in rv[1:3]:
            self.add(part)
        for part in rv[3:5]:
            self.add(None if part is None else list(part))


#: The instructions that read or write a module's namespace (not attributes: ``x.best``
#: does not make a global ``best`` part of the digest).
_GLOBAL_OPS = {"LOAD_GLOBAL", "LOAD_NAME", "STORE_GLOBAL", "DELETE_GLOBAL", "STORE_NAME", "DELETE_NAME"}


def _global_names(co):
    """The global names a code object and the code nested in it use, in order, once each."""
    out, stack = {}, [co]
    while stack:
        c = stack.pop(0)
        for ins in dis.get_instructions(c):
            if ins.opname in _GLOBAL_OPS:
                out.setdefault(ins.argval, None)
        stack.extend(k for k in c.co_consts if isinstance(k, types.CodeType))
    return list(out)
