"""The example scripts run to completion and write their figures."""
import importlib.util
import os
import pathlib
import subprocess
import sys

import pytest
from PIL import Image

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def _env():
    """The test process's environment, with a headless matplotlib and stridemap importable
    from wherever this process imports it (installed package or the source tree)."""
    env = dict(os.environ, MPLBACKEND="Agg")
    spec = importlib.util.find_spec("stridemap")
    where = str(pathlib.Path(spec.origin).parent.parent) if spec and spec.origin else str(ROOT / "python")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (where, env.get("PYTHONPATH", "")) if p)
    return env


@pytest.mark.parametrize("script, figure, expect, animation", [
    ("bounding_demo.py", "bounding_gait.png", ["|det DP| = 0.500000", "symmetry residual of eq (16)"],
     "bounding_gait.gif"),
    ("slip_quickstart.py", "slip_gait.png", ["eigenvalues of DP"], None),
])
def test_example_runs_and_writes_its_figure(tmp_path, script, figure, expect, animation):
    out = tmp_path / "out"
    run = subprocess.run([sys.executable, str(EXAMPLES / script), "--out", str(out)],
                         capture_output=True, text=True, cwd=tmp_path, env=_env(), timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    for text in expect:
        assert text in run.stdout, run.stdout
    path = out / figure
    assert path.is_file(), f"{script} did not write {path}"
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert path.stat().st_size > 10_000
    if animation is not None:   # the GIF next to the PNG, with the frames the script reports
        frames = int(run.stdout.split("Animation of one stride (")[1].split(" frames)")[0])
        with Image.open(out / animation) as im:
            assert im.format == "GIF" and im.n_frames == frames > 1
