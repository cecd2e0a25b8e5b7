"""The built site renders in a browser and its internal links hold.

Headless Chromium (Debian ``chromium``) loads the front page, an API page and a notebook
page and dumps the DOM it rendered; the checks read that DOM: the page title, the search
box, the object's description on the API page, a figure that a notebook cell drew, and no
browser error page. The link check parses every built HTML file: every relative ``href`` and
``src`` must name an existing file and every ``#anchor`` an ``id`` of its target page.
"""
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


class _Page(HTMLParser):
    """The title, ids, links, images and search inputs of one HTML page."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.title, self._in_title = "", False
        self.ids, self.links, self.images, self.searches, self.classes = set(), [], [], [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("id", "name"):
            if a.get(key):
                self.ids.add(a[key])
        for key in ("href", "src"):
            if a.get(key) is not None and tag not in ("input", "form"):
                self.links.append((tag, key, a[key]))
        if tag == "img":
            self.images.append(a)
        if tag == "input" and (a.get("type") == "search" or a.get("name") == "q"):
            self.searches.append(a)
        if a.get("class"):
            self.classes.append((tag, a["class"]))
        self._in_title = tag == "title"

    def handle_endtag(self, tag):
        if tag == "title":
            self._in_title = False

    def handle_data(self, data):
        if self._in_title:
            self.title += data


def parse(text):
    page = _Page()
    page.feed(text)
    return page


def render(path, tmp_path):
    """The DOM of ``path`` after Chromium has loaded it (scripts run)."""
    if CHROMIUM is None:
        pytest.fail("chromium is not installed (scripts/setup.sh installs the Debian package)")
    run = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                          f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=5000",
                          "--dump-dom", path.resolve().as_uri()],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    dom = run.stdout
    # Chromium's own error page (a missing file) has neterror markup and no site content.
    assert "neterror" not in dom and "ERR_FILE_NOT_FOUND" not in dom, dom[:500]
    return dom


def test_index_renders(site, tmp_path):
    page = parse(render(site / "index.html", tmp_path))
    assert page.title.strip().startswith("stridemap"), page.title
    assert page.searches, "no search box on the front page"
    # the toctree links to the user guide and the API reference
    hrefs = {href for _, _, href in page.links}
    assert "getting_started.html" in hrefs and "api/index.html" in hrefs


def test_api_page_renders(site, tmp_path):
    page = parse(render(site / "api" / "stridemap.ReturnMap.html", tmp_path))
    assert "stridemap.ReturnMap" in page.title, page.title
    assert page.searches, "no search box on the API page"
    # the class and its methods are described, with numpydoc's parameter lists
    for anchor in ("stridemap.ReturnMap", "stridemap.ReturnMap.__call__", "stridemap.ReturnMap.jacobian",
                   "stridemap.ReturnMap.batch"):
        assert anchor in page.ids, anchor
    assert any(tag == "dl" and "field-list" in cls for tag, cls in page.classes)


def test_notebook_page_shows_its_figures(site, tmp_path):
    path = site / "notebooks" / "00_core_quickstart.html"
    page = parse(render(path, tmp_path))
    assert page.searches
    # Images that the executed notebook drew: PNG outputs that myst-nb wrote into _images
    # (none exist before execution: the notebooks are committed without outputs).
    drawn = [img for img in page.images if "_images" in img.get("src", "")]
    assert drawn, "no figure on the notebook page"
    for img in drawn:
        target = (path.parent / unquote(urlsplit(img["src"]).path)).resolve()
        assert target.is_file() and target.stat().st_size > 1000, target


def _html_files(site):
    """The pages (the theme's template fragments in _static are not pages)."""
    return sorted(p for p in site.rglob("*.html") if not {"_sources", "_static"} & set(p.relative_to(site).parts))


def test_internal_links_resolve(site):
    files = _html_files(site)
    assert len(files) > 50
    pages = {p.resolve(): parse(p.read_text(errors="replace")) for p in files}
    broken = []
    for path, page in pages.items():
        for tag, key, url in page.links:
            parts = urlsplit(url)
            if parts.scheme or parts.netloc or url.startswith(("mailto:", "data:", "javascript:")) or url in ("", "#"):
                continue
            target = (path.parent / unquote(parts.path)).resolve() if parts.path else path
            if target.is_dir():
                target = target / "index.html"
            if not target.exists():
                broken.append(f"{path.relative_to(site.resolve())}: {tag} {key}={url} (no file)")
                continue
            if parts.fragment and target.suffix == ".html":
                ids = pages[target].ids if target in pages else parse(target.read_text(errors="replace")).ids
                if unquote(parts.fragment) not in ids:
                    broken.append(f"{path.relative_to(site.resolve())}: {url} (no id {parts.fragment!r})")
    assert not broken, f"{len(broken)} broken internal links:\n" + "\n".join(broken[:50])
