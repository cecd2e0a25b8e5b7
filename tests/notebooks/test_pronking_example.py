"""examples/pronking_pitch_control.py runs in quick mode and writes, per scenario, the
numbers docs/pronking.md reports: apex pitch and gamma_dif extremes, speeds, strides, falls."""
import json
import subprocess
import sys

from test_examples_run import EXAMPLES, _env


def test_pronking_example_writes_its_json(tmp_path):
    out = tmp_path / "pronk.json"
    run = subprocess.run([sys.executable, str(EXAMPLES / "pronking_pitch_control.py"), "--quick", "--json", str(out)],
                         capture_output=True, text=True, cwd=tmp_path, env=_env(), timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    data = json.loads(out.read_text())
    assert {"k14_full_range", "k7_full_range", "k7_full_range_10pct_model_error",
            "k14_full_range_no_pitch_control", "k14_0.6_to_1.0"} <= set(data)
    for name, s in data.items():
        for key in ("max_abs_apex_pitch_deg", "max_abs_gamma_dif_deg", "speed_range_m_s", "strides", "fell"):
            assert key in s, (name, key)
        assert isinstance(s["fell"], bool) and s["strides"] >= 1
        assert s["max_abs_gamma_dif_deg"] <= 10.0 + 1e-9          # the limit of (18)
    assert data["k14_full_range_no_pitch_control"]["max_abs_gamma_dif_deg"] == 0.0
    assert "design_inertia(14000, 13, 20, 0.25) = 0.8116" in run.stdout
