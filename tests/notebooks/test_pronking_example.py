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
    # The tuned leg-positioning controller (stridemap.studies.pronking.tuning.TUNED_GAINS) beside the
    # seed's: the seed's staircase (run in full also with --quick) at k = 14 and 7 kN/m and
    # with the 10 % model error runs to its end within the seed's 2 deg (measured 1.02,
    # 1.43 and 1.74 deg) with |gamma_dif| <= 10 deg (measured at most 6.3 deg), where the
    # seed controller pitches 10.4 deg or falls.
    for name in ("tuned_k14_full_range", "tuned_k7_full_range", "tuned_k7_full_range_10pct_model_error"):
        s = data[name]
        assert not s["fell"] and s["strides"] == 64, (name, s)     # the whole staircase
        assert s["max_abs_apex_pitch_deg"] <= 2.0 and s["max_abs_gamma_dif_deg"] <= 10.0 + 1e-9, (name, s)
