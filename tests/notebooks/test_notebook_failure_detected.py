"""The notebook check is itself tested: the notebooks are executed by the documentation
build (scripts/docs.sh, myst-nb with docs/conf.py's settings), and a notebook whose cell
raises must fail that build, while the same notebook without the failing cell builds."""
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

pytest.importorskip("myst_nb", reason="the docs extra (pip install '.[docs]') is not installed")
pytest.importorskip("numpydoc", reason="the docs extra (pip install '.[docs]') is not installed")

DOCS = Path(__file__).resolve().parents[2] / "docs"


def _build(src, cells):
    """Build a one-notebook site with the configuration of docs/ (-c docs), with the
    options of scripts/docs.sh (-T: the failing cell and its traceback are printed); the
    process's return code and output."""
    if src.exists():
        shutil.rmtree(src)
    src.mkdir()
    (src / "index.md").write_text("# Index\n\n```{toctree}\nnb\n```\n")
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("# A notebook")] + [nbformat.v4.new_code_cell(c) for c in cells]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, src / "nb.ipynb")
    run = subprocess.run([sys.executable, "-m", "sphinx", "-T", "-b", "html", "-E", "-W", "--keep-going", "-n", "-q",
                          "-c", str(DOCS), str(src), str(src / "_build")],
                         capture_output=True, text=True, timeout=600)
    return run.returncode, run.stdout + run.stderr


def test_broken_notebook_fails_the_docs_build(tmp_path):
    code, out = _build(tmp_path / "good", ["x = 1", "print('executed' + '-at-build')"])
    assert code == 0, out
    # executed: its output (a string the source does not contain) is on the page
    assert "executed-at-build" in (tmp_path / "good" / "_build" / "nb.html").read_text()
    code, out = _build(tmp_path / "bad", ["x = 1", "raise RuntimeError('broken on purpose')"])
    # sphinx-build exits non-zero when the execution fails (nb_execution_raise_on_error)
    assert code != 0, out
    # the log names the notebook, shows the cell and its exception
    assert "nb.ipynb" in out and "CellExecutionError" in out and "broken on purpose" in out
