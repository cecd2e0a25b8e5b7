"""Sphinx configuration of the stridemap documentation (built by scripts/docs.sh)."""
import importlib
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE / "_ext"))

import public_api  # noqa: E402
import stridemap  # noqa: E402

project = "stridemap"
author = "the stridemap authors"
copyright = "2026, the stridemap authors"
release = version = stridemap.__version__

extensions = [
    "myst_nb",                    # Markdown pages (MyST) and the notebooks, executed
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "sphinx.ext.mathjax",
    "breathe",                    # the C++ extension point, from Doxygen's XML
]

# -- sources -------------------------------------------------------------------------------
# docs/notebooks is a symbolic link to the repository's notebooks/ (they stay where they are).
exclude_patterns = ["_build", "README.md", "**.ipynb_checkpoints", "_ext"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"
nitpicky = True

# -- MyST and the notebooks ----------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
# Every notebook runs at each build, in quick mode (scripts/docs.sh sets STRIDEMAP_QUICK=1),
# in its own directory; a cell that raises fails the build.
nb_execution_mode = "force"
nb_execution_raise_on_error = True
nb_execution_show_tb = True
# The longest quick-mode notebook takes about 2 min on a loaded 2-core machine; a cell
# ten times slower than that is a hang.
nb_execution_timeout = 1200
nb_merge_streams = True

# -- API reference -------------------------------------------------------------------------
autodoc_default_options = {"members": False}
autodoc_typehints = "none"         # numpydoc's Parameters sections carry the types
autodoc_member_order = "bysource"
autosummary_generate = False       # the pages are written by write_api_pages below
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# -- C++ -----------------------------------------------------------------------------------
breathe_projects = {"stridemap": str(HERE / "_build" / "doxygen" / "xml")}
breathe_default_project = "stridemap"
breathe_default_members = ("members",)

# References the build cannot resolve because their targets live in other projects'
# documentation (no intersphinx: the build reads nothing from the network).
nitpick_ignore_regex = [
    (r"cpp:.*", r"(std|Eigen)(::.*)?"),
    (r"cpp:identifier", r"stridemap"),   # the namespace, which has no declaration of its own
    (r"py:.*", r"(numpy|scipy|xarray|dask|matplotlib|collections|typing|cvxpy|zarr|tqdm|pathlib|concurrent)(\..*)?"),
]

# -- HTML ----------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"stridemap {release}"
html_static_path = []
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}


# -- the API pages, one per public name ----------------------------------------------------
def _title(text, char="="):
    return f"{text}\n{char * len(text)}\n"


def write_api_pages(app):
    """Write docs/api/: an index, a page per public module listing its names (linking
    each to its canonical page), and a page per public name (public_api.walk). Only for a
    build of docs/ itself (a test builds other sources with this configuration)."""
    if Path(app.srcdir).resolve() != HERE:
        return
    modules, objects, aliases = public_api.walk()
    out = HERE / "api"
    out.mkdir(exist_ok=True)
    pages = {}
    children = {path: [] for path in modules}
    for path in list(modules)[1:]:
        children[path.rsplit(".", 1)[0]].append(path)
    for path, obj in objects.items():
        children[path.rsplit(".", 1)[0]].append(path)
    pages["index"] = (_title("API reference")
                      + "\nOne page per public name of ``stridemap`` (its ``__all__`` and the "
                        "``__all__`` of each public module), generated from the docstrings. "
                        "An object re-exported at several places has one page, at its "
                        "shortest path; the module pages list every name.\n\n"
                      + ".. toctree::\n   :maxdepth: 1\n\n"
                      + "".join(f"   {p}\n" for p in modules))
    for path, (module, names) in modules.items():
        lines = [_title(f"``{path}``"), f".. automodule:: {path}\n   :no-members:\n"]
        if names:
            lines.append(".. autosummary::\n")
            for n in names:        # relative to the module where it lives there (autosummary)
                target = aliases[f"{path}.{n}"]
                lines.append(f"   {target[len(path) + 1:]}" if target.startswith(path + ".") else f"   ~{target}")
            lines.append("")
        own = [c for c in children[path] if c in objects]
        if own:
            lines.append(".. toctree::\n   :hidden:\n")
            lines += [f"   {c}" for c in own]
            lines.append("")
        pages[path] = "\n".join(lines) + "\n"
    for path, obj in objects.items():
        parent, name = path.rsplit(".", 1)
        directive = public_api.kind(obj)
        body = [_title(f"``{path}``"), f".. currentmodule:: {parent}\n", f".. auto{directive}:: {name}"]
        if directive == "class":
            body.append("   :members:\n   :special-members: __call__\n   :inherited-members: object")
        if directive == "data":
            body.append("   :no-value:")
        pages[path] = "\n".join(body) + "\n"
    for name, text in pages.items():
        target = out / f"{name}.rst"
        if not target.exists() or target.read_text() != text:   # unchanged pages stay unread
            target.write_text(text)
    for stale in out.glob("*.rst"):
        if stale.stem not in pages:
            stale.unlink()


# -- docstrings: plain-text maths ---------------------------------------------------------
def _escape_bars(line):
    """``|x|`` is an absolute value in stridemap's docstrings, not a reST substitution:
    escape every ``|`` outside inline literals."""
    parts = line.split("``")
    for i in range(0, len(parts), 2):          # the even parts lie outside ``literals``
        parts[i] = parts[i].replace("|", "\\|")
    return "``".join(parts)


def escape_docstring(app, what, name, obj, options, lines):
    doc = type(obj).__doc__ if not isinstance(obj, type) else None
    if what in ("data", "attribute") and doc and lines and type(obj).__module__.split(".")[0] != "stridemap" \
            and (" ".join(lines).split()[:8] == doc.split()[:8] or "ndarray(shape, dtype=float" in " ".join(lines)):
        lines[:] = []                          # a constant without a comment: not its type's docstring
        return
    literal_indent = None                      # inside a literal block (after "::")
    for i, line in enumerate(lines):
        indent = len(line) - len(line.lstrip())
        if literal_indent is not None:
            if line.strip() and indent <= literal_indent:
                literal_indent = None
            else:
                continue
        if line.rstrip().endswith("::"):
            literal_indent = indent
        if line.lstrip().startswith(("===", "---")):
            continue
        lines[i] = _escape_bars(line)


# -- references inside docstrings ------------------------------------------------------------
_CANONICAL = {}      # id(object) -> canonical dotted path of its API page


def _lookup(path):
    """The object at a dotted path under stridemap, or None."""
    parts = path.split(".")
    if parts[0] != "stridemap":
        return None
    obj = stridemap
    for i, part in enumerate(parts[1:], start=2):
        try:                                   # a submodule first: gaits.gait_class is also a function
            obj = importlib.import_module(".".join(parts[:i]))
            continue
        except ImportError:
            pass
        try:
            obj = getattr(obj, part)
        except AttributeError:
            return None
    return obj


def resolve_reference(app, env, node, contnode):
    """Resolve a Python reference the domain did not: a short name (``:func:`tune```) or a
    path through a re-export (``stridemap.continuation.Family``) links to the canonical
    page of the object it names; a name of the package with no page of its own (a private
    module) is shown as code. Anything else stays unresolved, and the build fails on it."""
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip(".~")
    module, cls = node.get("py:module"), node.get("py:class")
    if not module and node["refdoc"].startswith("api/"):     # the module of an API page
        module = node["refdoc"][len("api/"):]
    candidates = [target]
    if module:
        candidates += [f"{module}.{cls}.{target}" if cls else None, f"{module}.{target}"]
        head = module
        while "." in head:                      # the enclosing packages of the module
            head = head.rsplit(".", 1)[0]
            candidates.append(f"{head}.{target}")
    domain = env.get_domain("py")
    for candidate in filter(None, candidates):
        owner, _, attr = candidate.rpartition(".")
        obj = _lookup(candidate)
        if obj is None:
            continue
        canonical = _CANONICAL.get(id(obj))
        if canonical is None and owner:         # a method or attribute of a documented class
            parent = _CANONICAL.get(id(_lookup(owner)))
            canonical = f"{parent}.{attr}" if parent else None
        if canonical:
            for role in ("obj",):
                ref = domain.resolve_xref(env, node["refdoc"], app.builder, role, canonical, node, contnode)
                if ref is not None:
                    return ref
        return contnode                        # part of the package, without a page
    kinds = {"mod": {"module"}, "class": {"class", "exception"}, "exc": {"class", "exception"},
             "func": {"function", "method"}, "meth": {"method", "function"}}.get(node["reftype"])
    matches = [name for name, entry in domain.objects.items()
               if name.endswith("." + target) and (kinds is None or entry.objtype in kinds)]
    if len(matches) == 1:
        return domain.resolve_xref(env, node["refdoc"], app.builder, "obj", matches[0], node, contnode)
    return None


def setup(app):
    modules, objects, aliases = public_api.walk()
    for path, (module, _) in modules.items():
        _CANONICAL.setdefault(id(module), path)
    for path, obj in objects.items():
        _CANONICAL.setdefault(id(obj), path)
    app.connect("builder-inited", write_api_pages)
    app.connect("autodoc-process-docstring", escape_docstring, priority=100)   # before numpydoc
    app.connect("missing-reference", resolve_reference)
