"""The notebook check is itself tested: a notebook whose cell raises must fail nbmake."""
import subprocess
import sys

import nbformat


def test_broken_notebook_fails_the_run(tmp_path):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("x = 1"), nbformat.v4.new_code_cell("raise RuntimeError('broken on purpose')")]
    path = tmp_path / "broken.ipynb"
    nbformat.write(nb, path)
    run = subprocess.run([sys.executable, "-m", "pytest", "--nbmake", str(path), "-q", "-p", "no:cacheprovider"],
                         capture_output=True, text=True, cwd=tmp_path, timeout=300)
    # pytest exits 1 when a collected test (here: the notebook) fails.
    assert run.returncode == 1, run.stdout + run.stderr
    assert "broken on purpose" in run.stdout + run.stderr
