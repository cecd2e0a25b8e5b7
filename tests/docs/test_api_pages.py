"""The API reference has a page for every public name of stridemap and for no other.

A public name is a name of ``stridemap.__all__`` or of the ``__all__`` of a public module
reached from it (docs/_ext/public_api.py); an object re-exported at several places has one
page, at its shortest path. The record of names the package promises
(tests/python/test_public_names.py) is checked against the pages too.
"""
import importlib.util
import warnings
from pathlib import Path

import public_api
import stridemap as sm

ROOT = Path(__file__).resolve().parents[2]


def _pages(site):
    return {p.stem for p in (site / "api").glob("*.html") if p.stem != "index"}


def test_every_public_name_has_a_page_and_no_page_is_stale(site):
    modules, objects, aliases = public_api.walk()
    expected = set(modules) | set(objects)
    pages = _pages(site)
    assert sorted(expected - pages) == [], "public names without an API page"
    assert sorted(pages - expected) == [], "API pages of names that are no longer public"
    # every public path, canonical or re-exported, leads to a page
    assert all(target in pages for target in aliases.values())
    # the top-level names themselves, each with its own page (or its module's)
    assert {f"stridemap.{n}" for n in sm.__all__} <= pages


def test_the_promised_names_have_pages(site):
    """Every name of the record that the package reaches without a DeprecationWarning
    and that a public module lists in its __all__ has a page."""
    spec = importlib.util.spec_from_file_location("public_names", ROOT / "tests" / "python" / "test_public_names.py")
    record = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(record)
    _, _, aliases = public_api.walk()
    pages = _pages(site)
    covered = 0
    for path in record.PATHS:
        with warnings.catch_warnings():
            warnings.simplefilter("error", DeprecationWarning)
            try:
                record.resolve(path)
            except DeprecationWarning:
                continue              # a moved name: documented at its new place
        full = f"stridemap.{path}"
        parent, name = full.rsplit(".", 1)
        module = record.resolve(parent[len("stridemap."):]) if parent != "stridemap" else sm
        if name in getattr(module, "__all__", ()):
            assert aliases.get(full) in pages, full
            covered += 1
    # the whole top level of the record that is not deprecated is in __all__ (43 names)
    top = [p for p in record.PATHS if "." not in p]
    assert covered >= len(sm.__all__) and len(top) > len(sm.__all__)
