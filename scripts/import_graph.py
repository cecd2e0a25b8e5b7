"""The import graph of the stridemap Python package, read from the source with ast.

Prints every module's size and floor (the length of its longest chain of stridemap imports
downward), the imports of stridemap modules written inside functions, and the cycles.
Usage: python scripts/import_graph.py [package_dir]
"""
import ast
import sys
from pathlib import Path

PKG = "stridemap"


def module_name(root, path):
    rel = path.relative_to(root.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def resolve(mod, is_pkg, node):
    """The absolute names a node imports (module, or module.name for `from m import name`)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
    if node.level:
        base = base[: len(base) - (node.level - 1)]
        target = ".".join(base + ([node.module] if node.module else []))
    else:
        target = node.module or ""
    return [target] + [f"{target}.{a.name}" for a in node.names]


def scan(root):
    modules = {}
    for path in sorted(root.rglob("*.py")):
        modules[module_name(root, path)] = path
    edges, lazy, sizes = {}, [], {}
    for mod, path in modules.items():
        tree = ast.parse(path.read_text())
        sizes[mod] = len(path.read_text().splitlines())
        is_pkg = path.name == "__init__.py"
        deps = set()
        func_nodes = set()
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for sub in ast.walk(fn):
                    if isinstance(sub, (ast.Import, ast.ImportFrom)):
                        func_nodes.add(id(sub))
        for node in ast.walk(tree):
            if not isinstance(node, (ast.Import, ast.ImportFrom)):
                continue
            names = resolve(mod, is_pkg, node)
            if isinstance(node, ast.ImportFrom) and all(n in modules for n in names[1:]) and len(names) > 1:
                names = names[1:]   # `from package import module`: the modules, not the package
            for name in names:
                # the longest known module the name refers to
                parts = name.split(".")
                while parts and ".".join(parts) not in modules:
                    parts.pop()
                if not parts or parts[0] != PKG:
                    continue
                target = ".".join(parts)
                if target == mod:
                    continue
                if id(node) in func_nodes and (mod, node.lineno, target) not in lazy:
                    lazy.append((mod, node.lineno, target))
                deps.add(target)
        edges[mod] = deps
    return modules, edges, lazy, sizes


def cycles(edges):
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in edges:
        if v not in index:
            visit(v)
    return out


def floors(edges, ignore_init=True):
    """Longest chain of imports below each module (package ``__init__`` files, which
    re-export, count as no floor of their own). The root package is left out as a
    target: ``from .. import _core`` reads as an import of it (the C++ extension has no
    source here), and it only re-exports, on top of everything."""
    memo = {}

    def depth(v, seen):
        if v in memo:
            return memo[v]
        if v in seen:
            return 0
        seen = seen | {v}
        below = [w for w in edges.get(v, ()) if not (ignore_init and is_init(w))]
        # a package's __init__ re-exports: it adds no floor of its own
        memo[v] = (0 if v in inits else 1) + max((depth(w, seen) for w in below), default=0)
        return memo[v]

    is_init = lambda m: m == PKG
    return {v: depth(v, frozenset()) for v in edges}


inits = set()

if __name__ == "__main__":
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "python/stridemap")
    modules, edges, lazy, sizes = scan(root)
    inits.update(m for m, p in modules.items() if p.name == "__init__.py")
    fl = floors(edges)
    print(f"{'module':40s} {'lines':>5s} {'floor':>5s}")
    for m in sorted(modules, key=lambda m: (fl[m], m)):
        print(f"{m:40s} {sizes[m]:5d} {fl[m]:5d}")
    print(f"\nmodules: {len(modules)}  floors: {max(fl.values())}  "
          f"max size: {max(sizes.values())} ({max(sizes, key=sizes.get)})")
    print(f"function-level imports of stridemap modules: {len(lazy)}")
    for m, line, t in lazy:
        print(f"  {m}:{line} -> {t}")
    cyc = cycles({m: {w for w in d if w != PKG} for m, d in edges.items()})
    print(f"cycles (the root package left out): {len(cyc)}")
    for c in cyc:
        print("  " + " <-> ".join(c))
