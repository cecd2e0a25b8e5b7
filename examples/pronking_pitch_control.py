"""Seed 000 scenarios: the pronk under pitch control by the touchdown-angle difference.

Runs, per scenario, the commanded speed staircase of Fig 4 (0.35 to 1.3 m/s) and writes
``max_abs_apex_pitch_deg``, ``max_abs_gamma_dif_deg``, ``speed_range_m_s`` (min and max
of the commanded and reached forward speeds), ``strides``, ``fell`` (and the steady
speed error and the failure message) to the JSON file:

    python examples/pronking_pitch_control.py [--quick] [--json FILE]

Scenarios: k = 14 kN/m (Fig 4), k = 7 kN/m (Fig 5), k = 7 kN/m with the controller's
body mass, stiffness and damping overestimated by 10 % (Fig 7), k = 14 kN/m without pitch
control (gamma_dif = 0), and k = 14 kN/m over the reduced range 0.6 to 1.0 m/s, all with
the seed's controller; then the first three again (``tuned_...``) with the leg-positioning
pitch feedback tuned by ``sm.tune`` (TUNED_GAINS below, stridemap.studies.pronking.tuning), and again
(``robust_...``) with the gains of the robust tuning over starts and stiffness errors
(ROBUST_GAINS below: its pitch gains, speed and energy gains and outer speed loop gain),
always on the seed's staircase (also with ``--quick``).
"""
import argparse
import json
import math
import pathlib
import sys

import numpy as np

import stridemap as sm
from stridemap.studies.pronking import scenarios as ps
from stridemap.studies.pronking import tuning as pt


#: (seed_law_gain, pitch_gain, pitch_rate_gain) of the tuned controller, found by
#: stridemap.studies.pronking.tuning.tune_pitch_feedback(): a coarse grid of 48 points, then sm.tune
#: (LN_BOBYQA) on the worst peak |apex pitch| of the three staircase scenarios below (a fall
#: is infeasible), then sm.tune again with initial pitches of -0.5, 0 and 0.5 deg and the
#: quick staircase too (return code 1 both times); tests/python/test_pronk_tuning.py
#: re-runs a quick version of that search.
TUNED_GAINS = pt.TUNED_GAINS

#: The robust gains (stridemap.studies.pronking.tuning.ROBUST_X over ROBUST_NAMES, found by
#: pronk_tuning.tune_robust(): the worst peak over 198 tilted starts x stiffness errors),
#: including the outer speed loop's gain.
ROBUST_GAINS = pt.robust_parameters(pt.ROBUST_X, pt.ROBUST_NAMES)


def scenarios(quick):
    ramp = 20 if quick else 40
    hold = 6 if quick else 12
    full = ps.speed_profile(0.35, 1.3, hold=hold, ramp_strides=ramp, steps=5)
    reduced = ps.speed_profile(0.6, 1.0, hold=hold, ramp_strides=ramp, steps=5)
    # The tuned controller's claim is about the seed's staircase: it runs in full in both
    # modes (64 strides take well under a second).
    seed = ps.speed_profile(0.35, 1.3, hold=12, ramp_strides=40, steps=5)
    k14 = sm.models.Pronking(stiffness=14000.0)
    k7 = sm.models.Pronking(stiffness=7000.0)
    wrong = {"body_mass": 13.0 * 1.1, "stiffness": 7000.0 * 1.1, "damping": 20.0 * 1.1}
    return {
        "k14_full_range": (k14, full, {}),
        "k7_full_range": (k7, full, {}),
        "k7_full_range_10pct_model_error": (k7, full, {"controller_model": wrong}),
        "k14_full_range_no_pitch_control": (k14, full, {"pitch_control": False}),
        "k14_0.6_to_1.0": (k14, reduced, {}),
        "tuned_k14_full_range": (k14, seed, TUNED_GAINS),
        "tuned_k7_full_range": (k7, seed, TUNED_GAINS),
        "tuned_k7_full_range_10pct_model_error": (k7, seed, {"controller_model": wrong, **TUNED_GAINS}),
        "robust_k14_full_range": (k14, seed, ROBUST_GAINS),
        "robust_k7_full_range": (k7, seed, ROBUST_GAINS),
        "robust_k7_full_range_10pct_model_error": (k7, seed, {"controller_model": wrong, **ROBUST_GAINS}),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter speed profiles (not for the tuned runs)")
    ap.add_argument("--json", type=pathlib.Path, default=None, help="write the results here")
    args = ap.parse_args(argv)
    out = {}
    for name, (model, speeds, kw) in scenarios(args.quick).items():
        r = ps.run_scenario(model, speeds, **{"speed_integral_gain": 0.3, **kw})
        s = r.summary()
        s["failure"] = r.failure
        out[name] = s
        print(f"{name:38s} strides {s['strides']:3d} fell {str(s['fell']):5s} "
              f"max|pitch| {s['max_abs_apex_pitch_deg']:6.2f} deg  max|gamma_dif| "
              f"{s['max_abs_gamma_dif_deg']:6.2f} deg  speeds {s['speed_range_m_s'][0]:.2f}-"
              f"{s['speed_range_m_s'][1]:.2f} m/s  steady speed error {s['max_steady_speed_error_m_s']:.3f} m/s")
    print(f"design_inertia(14000, 13, 20, 0.25) = {sm.models.Pronking.design_inertia(14000, 13, 20, 0.25):.4f} kg m^2")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        clean = {k: {a: (None if isinstance(b, float) and not math.isfinite(b) else b) for a, b in v.items()}
                 for k, v in out.items()}
        args.json.write_text(json.dumps(clean, indent=2))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
