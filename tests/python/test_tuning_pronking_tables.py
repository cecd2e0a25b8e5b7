"""The tables of docs/pronking.md under the seed's law (15)-(21), each number asserted with its
tolerance: the scenarios of examples/pronking_pitch_control.py (full mode, the seed's
staircase) and the sensitivity of the steady pronk to the leg inertia I_l and the leg CoM
distance l_1. The tuned laws' tables are in test_pronk_tuning.py.

A number printed to d decimals is asserted to half a unit of its last decimal (the runs are
deterministic; the default map at rtol 1e-10 reproduces them to ~1e-9). Cost: about 3 s.
"""
import math
import pathlib
import sys

import numpy as np
import pytest

import stridemap as sm
from stridemap.studies.pronking import scenarios as ps

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "examples"))
import pronking_pitch_control as example  # noqa: E402


def half_unit(printed):
    """Half a unit of the last decimal of the printed number (a string)."""
    return 0.5 * 10.0 ** -len(printed.split(".")[1]) if "." in printed else 0.5


@pytest.fixture(scope="module")
def runs():
    out = {}
    for name, (model, speeds, kw) in example.scenarios(False).items():
        if name in SCENARIOS:
            out[name] = ps.run_scenario(model, speeds, **{"speed_integral_gain": 0.3, **kw}).summary()
    return out


# docs/pronking.md, "Scenarios": strides run, fell, max |apex pitch| (deg), max |gamma_dif|
# (deg), speeds (commanded and reached, m/s), steady speed error (m/s; None: not defined, fell).
SCENARIOS = {
    "k14_full_range": (64, False, "10.4", "10", ("0.30", "1.56"), "0.43"),
    "k7_full_range": (54, True, "3.4", "10", ("0.10", "1.58"), "0.22"),
    "k7_full_range_10pct_model_error": (5, True, "3.8", "10", ("0.19", "1.02"), None),
    "k14_full_range_no_pitch_control": (5, True, "4.1", "0", ("-0.31", "0.63"), None),
    "k14_0.6_to_1.0": (64, False, "1.80", "10", ("0.52", "1.00"), "0.021"),
}


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_the_scenario_table(runs, name):
    strides, fell, pitch, gdif, (lo, hi), err = SCENARIOS[name]
    s = runs[name]
    assert s["strides"] == strides and s["fell"] == fell
    assert s["max_abs_apex_pitch_deg"] == pytest.approx(float(pitch), abs=half_unit(pitch))
    # gamma_dif: "10" is the limit of (18), reached exactly (saturated); "0" without pitch control
    assert s["max_abs_gamma_dif_deg"] == pytest.approx(float(gdif), abs=1e-9)
    assert s["speed_range_m_s"][0] == pytest.approx(float(lo), abs=half_unit(lo))
    assert s["speed_range_m_s"][1] == pytest.approx(float(hi), abs=half_unit(hi))
    if err is None:
        assert math.isnan(s["max_steady_speed_error_m_s"])
    else:
        assert s["max_steady_speed_error_m_s"] == pytest.approx(float(err), abs=half_unit(err))


# docs/pronking.md, "Sensitivity to I_l and l_1": the steady pronk at 0.8 m/s commanded
# (150 strides of the map from the cold start): gamma_dif (deg), apex thetad (deg/s),
# spectral radius; None: no steady pronk (the iteration falls).
SENSITIVITY = [
    (0.0, 0.0625, ("0.22", "2.9", "0.46")), (0.0, 0.125, ("-1.83", "1.1", "0.48")), (0.0, 0.1875, None),
    (1.0, 0.0625, ("-0.80", "2.7", "0.46")), (1.0, 0.125, ("-2.89", "0.7", "0.49")), (1.0, 0.1875, None),
    (2.0, 0.0625, ("-1.82", "2.7", "0.46")), (2.0, 0.125, ("-3.91", "0.5", "0.56")), (2.0, 0.1875, None),
]


@pytest.mark.parametrize("inertia_factor, leg_com, row", SENSITIVITY)
def test_the_sensitivity_table(inertia_factor, leg_com, row):
    model = sm.models.Pronking()
    m = model.with_parameters(leg_inertia=inertia_factor * model.parameters["leg_inertia"], leg_com=leg_com)
    policy = sm.policies.PronkPitchControl(0.8, 0.29)
    if row is None:
        # No steady pronk: the iteration falls, or it wanders unsettled, where the map's
        # Jacobian has spectral radius >= 1. Which it does turns on rounding (an unstable
        # orbit amplifies it): at (0, 0.1875) DOP853 at 1e-11 wanders 150 strides (radius
        # 1.05 at the last), DOP853 at 1e-13, CVODES and ARKODE at 1e-12 fall at strides
        # 61, 55 and 111 (docs/pronking.md).
        try:
            z, eig, P = ps.steady_gait(m, policy, [0.29, 0, 0.8, 0, 0.15, 0.15], strides=150)
            unsettled = np.max(np.abs(P(z) - z))
        except sm.StrideError:
            return
        assert unsettled > 1e-9 and np.max(np.abs(eig)) >= 1.0
        return
    z, eig, _ = ps.steady_gait(m, policy, [0.29, 0, 0.8, 0, 0.15, 0.15], strides=150)
    gdif, rate, rho = row
    assert np.degrees(z[4] - z[5]) == pytest.approx(float(gdif), abs=half_unit(gdif))
    assert np.degrees(z[3]) == pytest.approx(float(rate), abs=half_unit(rate))
    assert np.max(np.abs(eig)) == pytest.approx(float(rho), abs=half_unit(rho))
