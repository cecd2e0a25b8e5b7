"""The tests of the built documentation site (scripts/docs.sh builds it first)."""
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HTML = ROOT / "docs" / "_build" / "html"
sys.path.insert(0, str(ROOT / "docs" / "_ext"))


@pytest.fixture(scope="session")
def site():
    if not (HTML / "index.html").is_file():
        pytest.skip(f"no built site at {HTML.relative_to(ROOT)}: run scripts/docs.sh first")
    return HTML
