"""The seeds' models declared symbolically (tests/models/symbolic) reproduce the
hand-written C++ models: the same layout, and at several states of every phase sequence
the same stride (phases, events), P(z), DP and dP/dalpha.

Why the two should agree far below the integration tolerance: both run the same
integrator (dop853, rtol = atol = 1e-12) with the same step-size control on the same
equations. The stance fields differ only by rounding (the generated code evaluates
other, CSE-factored expressions), and both flights flow in closed form (the generator
recognises the constant accelerations of a ballistic flight and bounds its guards'
curvature by interval arithmetic; the hand-written models have their own bounds). So
P(z) differs by rounding amplified along the stride, not by the 1e-12 integration error.
"""
import numpy as np
import pytest

import stridemap as sm

sy = pytest.importorskip("stridemap.symbolic", reason="stridemap.symbolic not available")
if not callable(getattr(getattr(sy, "ModelBuilder", None), "build", None)):
    pytest.skip("stridemap.symbolic not available (no ModelBuilder.build)", allow_module_level=True)

from tests.models.symbolic import bounding as bounding_decl  # noqa: E402
from tests.models.symbolic import slip as slip_decl  # noqa: E402

#: Integration tolerances of every comparison: tight, so that the two maps follow
#: (nearly) the same steps and the bound below tests the models, not the integrator.
TOLS = dict(rtol=1e-12, atol=1e-12)
#: max |P_generated - P_hand-written| per component (absolute; the coordinates are of
#: order 0.1-10: m, rad, m/s, rad/s). Rounding (1e-16 relative) amplified by the
#: stride's sensitivity (|DP| up to ~1e2) stays below 1e-13; 1e-11 is the required agreement.
P_TOL = 1e-11
#: DP and dP/dalpha: column-wise relative, |J_gen[:, j] - J_hw[:, j]|_max <= 1e-9
#: max(|J_hw[:, j]|) (each column in its own unit: per coordinate of z, per parameter).
#: The sensitivities are integrated with the states at the same tolerances; the
#: required agreement is 1e-9.
JAC_TOL = 1e-9
#: Event times (s, absolute): located on the same dense output to root-finding rounding.
T_TOL = 1e-11

#: Hand-written sections the symbolic declaration cannot express (a symbolic section
#: ends at the next firing of the guard it starts after; these run from one event to
#: another, the factors of seed 003's eq. 23).
BOUNDING_FACTOR_SECTIONS = ("anterior_touchdown_to_posterior_liftoff", "posterior_liftoff_to_anterior_touchdown")


@pytest.fixture(scope="module")
def gen_slip():
    return slip_decl.build()()


@pytest.fixture(scope="module")
def gen_bounding():
    return bounding_decl.build()()


class Controls:
    """A policy that writes fixed values into named internal slots (touchdown angles and
    hip torques): the hand-written and the generated model take the same policy."""

    def __init__(self, **slots):
        self.slots = slots

    def build(self, model):
        return sm._core.FixedControls(model, list(self.slots), np.array(list(self.slots.values()), dtype=float))

    def __repr__(self):
        return f"Controls({self.slots})"


def _column_error(a, b):
    """max_j |a[:, j] - b[:, j]|_max / max(|b[:, j]|_max, tiny)."""
    scale = np.maximum(np.max(np.abs(b), axis=0), 1e-300)
    return float(np.max(np.max(np.abs(a - b), axis=0) / scale))


def compare(hw_model, gen_model, policy, section, z):
    """The two strides from z; asserts the event sequences and P, DP, dP/dalpha; returns
    (max |dP| of P(z), max |dP| of the stride with derivatives, DP column error,
    dP/dalpha column error)."""
    Ph = sm.ReturnMap(hw_model, policy, section=section, **TOLS)
    Pg = sm.ReturnMap(gen_model, policy, section=section, **TOLS)
    assert Pg.alpha_names == Ph.alpha_names
    np.testing.assert_array_equal(Pg.alpha, Ph.alpha)
    z = np.asarray(z, dtype=float)
    sh, sg = Ph.evaluate(z), Pg.evaluate(z)
    assert sg.phases == sh.phases
    assert [(e["guard"], e["from"], e["to"]) for e in sg.events] == \
        [(e["guard"], e["from"], e["to"]) for e in sh.events]
    np.testing.assert_allclose([e["time"] for e in sg.events], [e["time"] for e in sh.events], rtol=0, atol=T_TOL)
    assert sg.period == pytest.approx(sh.period, rel=0, abs=T_TOL)
    dz = float(np.max(np.abs(Pg(z) - Ph(z))))
    # with the sensitivities (integrated with the states: other steps than P(z)'s)
    dh, dg = Ph.evaluate(z, derivatives="all"), Pg.evaluate(z, derivatives="all")
    dzd = float(np.max(np.abs(dg.z - dh.z)))
    ej = _column_error(dg.jacobian, dh.jacobian)
    ea = _column_error(dg.parameter_jacobian, dh.parameter_jacobian)
    assert dz <= P_TOL, f"max |dP| = {dz:.3g}"
    assert dzd <= P_TOL, f"max |dP| with derivatives = {dzd:.3g}"
    assert ej <= JAC_TOL, f"DP column error {ej:.3g}"
    assert ea <= JAC_TOL, f"dP/dalpha column error {ea:.3g}"
    return dz, dzd, ej, ea


# -- layout -------------------------------------------------------------------------------
def _layout(model, drop_sections=()):
    return dict(states=list(model.state_names), parameters=list(model.parameter_names),
                units=list(model.parameter_units()), values=list(model.parameter_values),
                internal=list(model.internal_names), initial_p=list(model.initial_p()),
                phases=list(model.phase_names), guards=list(model.guard_names),
                sections=[s for s in model.section_names() if s not in drop_sections])


def test_slip_layout_is_the_hand_written_one(slip, gen_slip):
    # Same states, parameters (names, units, defaults), internal slots, phases, guards
    # (failures included, in the same order) and sections.
    assert _layout(gen_slip) == _layout(slip)


def test_bounding_layout_is_the_hand_written_one(bounding, gen_bounding):
    assert _layout(gen_bounding) == _layout(bounding, drop_sections=BOUNDING_FACTOR_SECTIONS)


def test_generated_models_check_their_parameters(gen_slip, gen_bounding):
    # The declared ranges ("positive") are checked as the hand-written check_parameters does.
    with pytest.raises(ValueError, match="stiffness"):
        type(gen_slip)(stiffness=-1.0)
    with pytest.raises(ValueError, match="inertia"):
        type(gen_bounding)(inertia=0.0)


# -- SLIP ---------------------------------------------------------------------------------
#: Apex states (y, xd) with a flight-stance-flight stride at gamma = 0.3 (tests/python/test_slip.py).
SLIP_STATES = [(1.0, 3.0), (0.97, 2.5), (1.02, 4.0), (1.5, 3.2), (1.2, 2.0), slip_decl.SEED_Z]


@pytest.mark.parametrize("z", SLIP_STATES)
@pytest.mark.parametrize("gamma", [0.3, 0.26])
def test_slip_stride_matches_the_hand_written_one(slip, gen_slip, z, gamma):
    policy = sm.policies.FixedTouchdown(angle=gamma)
    compare(slip, gen_slip, policy, "apex", z)
    stride = sm.ReturnMap(gen_slip, policy, **TOLS).evaluate(z)
    assert stride.phases == ["flight", "stance", "flight"]


@pytest.mark.parametrize("tol", [1e-6, 1e-12])
def test_generated_flight_is_ballistic_to_rounding(gen_slip, tol):
    # The premise of the comparisons: the generated flight is the closed form of the
    # hand-written one whatever the tolerance (it flows in closed form). From the apex (y, xd)
    # the toe reaches the ground after t = sqrt(2 (y - l0 cos gamma) / g) at x = xd t,
    # yd = -g t; only root-finding rounding remains (1e-12, as for the hand-written
    # model in test_slip.py), not the integration error (~tol = 1e-6).
    P = sm.ReturnMap(gen_slip, sm.policies.FixedTouchdown(angle=0.3), rtol=tol, atol=tol)
    for y, xd in ((1.0, 3.0), (1.5, 2.0)):
        td = [e for e in P.evaluate([y, xd]).events if e["guard"] == "touchdown"][0]
        t = np.sqrt(2.0 * (y - np.cos(0.3)) / 9.81)
        assert td["time"] == pytest.approx(t, rel=1e-12)
        np.testing.assert_allclose(td["x"], [xd * t, np.cos(0.3), xd, -9.81 * t], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("dl0", [-1e-4, -1e-6, -1e-7, 0.0, 1e-6, 1e-4])
def test_the_touchdown_of_a_fall_is_the_closed_forms_at_perturbed_leg_lengths(slip, gen_slip, dl0):
    # The closed-form search of either model's flight (the generated one with its interval
    # bound g (1 + 1e-12)): at l0 = 1 - 1e-6 its Newton polish once converged onto the zero
    # from above and returned a probe 1e-10 s past it, a wrong dP/dl0 by central differences.
    for model in (slip, gen_slip):
        P = sm.ReturnMap(model, sm.policies.FixedTouchdown(angle=0.3), section="apex", **TOLS)
        alpha = np.array(P.alpha)
        alpha[list(P.alpha_names).index("leg_length")] += dl0
        td = [e for e in P.evaluate([1.0, 3.0], alpha).events if e["guard"] == "touchdown"][0]
        t = np.sqrt(2.0 * (1.0 - (1.0 + dl0) * np.cos(0.3)) / 9.81)
        assert td["time"] == pytest.approx(t, rel=1e-13, abs=0.0), type(model).__name__


def test_slip_energy_matches(slip, gen_slip):
    # The declared energies equal the hand-written ones (the same closed form; rounding).
    Ph = sm.ReturnMap(slip, sm.policies.FixedTouchdown(angle=0.3))
    Pg = sm.ReturnMap(gen_slip, sm.policies.FixedTouchdown(angle=0.3))
    for z in SLIP_STATES:
        assert Pg.energy(z) == pytest.approx(Ph.energy(z), rel=1e-14)


# -- bounding -----------------------------------------------------------------------------
def _on_touchdown_level_set(td_a, z):
    """z with y on the anterior touchdown level set y = l0 cos(gamma_a) - L sin(theta)."""
    z = np.array(z, dtype=float)
    z[0] = 0.323 * np.cos(td_a) - 0.276 * np.sin(z[1])
    return z


#: (name, touchdown angles, hip torques, states on the anterior touchdown section, the
#: hand-written stride's phases). States are the seed gaits (python/stridemap/models/
#: bounding.py) and states found by scanning the section with the hand-written model.
BOUNDING_CASES = [
    ("bound", (0.20, 0.26), (0.0, 0.0),
     [[0.322965936451375, -0.023206545975564, 1.2, -0.048585848929677, -4.685648620654215],
      [0.3229, -0.03, 1.25, -0.06, -4.3], [0.33, -0.05, 1.1, -0.1, -3.5]],
     ["stance_anterior", "flight", "stance_posterior", "flight"]),
    ("bound_low_pitch", (0.165, 0.26), (0.0, 0.0),
     [bounding_decl.SEEDS[1][3]],
     ["stance_anterior", "flight", "stance_posterior", "flight"]),
    ("bound_with_torques", (0.20, 0.26), (0.5, -0.4),
     [[0.322965936451375, -0.023206545975564, 1.2, -0.048585848929677, -4.685648620654215]],
     ["stance_anterior", "flight", "stance_posterior", "flight"]),
    ("bound_double_stance", (0.20, 0.26), (0.0, 0.0),
     [_on_touchdown_level_set(0.20, z) for z in ([0, -0.02, 1.0, -0.6, -1.0], [0, -0.03, 1.0, -0.3, -1.5],
                                                 [0, -0.01, 0.9, -0.5, -0.5])],
     ["stance_anterior", "double_stance", "stance_posterior", "flight"]),
    ("bound_double_stance_with_torques", (0.20, 0.26), (-0.3, 0.3),
     [_on_touchdown_level_set(0.20, [0, -0.02, 1.0, -0.6, -1.0])],
     ["stance_anterior", "double_stance", "stance_posterior", "flight"]),
    # pronk-like: the posterior leg lands and lifts off inside the anterior stance
    ("pronk_like", (0.20, 0.20), (0.0, 0.0),
     [_on_touchdown_level_set(0.20, z) for z in ([0, -0.01, 1.0, -0.6, 0.5], [0, -0.01, 1.0, -0.55, 0.4])],
     ["stance_anterior", "double_stance", "stance_anterior", "flight"]),
    # the anterior leg hops alone
    ("anterior_hop", (0.20, 0.26), (0.0, 0.0),
     [_on_touchdown_level_set(0.20, [0, 0.03, 1.0, -0.3, -1.0])],
     ["stance_anterior", "flight"]),
]


def _bounding_policy(td, tau):
    return Controls(touchdown_anterior=td[0], touchdown_posterior=td[1], torque_anterior=tau[0],
                    torque_posterior=tau[1])


@pytest.mark.parametrize("name, td, tau, states, phases", BOUNDING_CASES, ids=[c[0] for c in BOUNDING_CASES])
def test_bounding_stride_matches_the_hand_written_one(bounding, gen_bounding, name, td, tau, states, phases):
    policy = _bounding_policy(td, tau)
    hw = sm.ReturnMap(bounding, policy, **TOLS)
    for z in states:
        # the case covers the phase sequence it is named after
        assert hw.evaluate(z).phases == phases
        compare(bounding, gen_bounding, policy, "anterior_touchdown", z)


def test_generated_touchdown_section_ends_at_the_first_anterior_touchdown(bounding, gen_bounding):
    # The one difference of the declaration (tests/models/symbolic/bounding.py): the
    # hand-written anterior_touchdown section ends only at an anterior touchdown from
    # flight, the generated one at the first anterior touchdown, here during the
    # posterior stance. Up to that event the strides are the same: the generated P(z) is
    # the hand-written stride's state at it, to P_TOL.
    policy = sm.policies.FixedTouchdown(anterior=0.20, posterior=0.26)
    z = _on_touchdown_level_set(0.20, [0, -0.15, 1.2, 0.0, -4.0])
    sh = sm.ReturnMap(bounding, policy, **TOLS).evaluate(z)
    sg = sm.ReturnMap(gen_bounding, policy, **TOLS).evaluate(z)
    first = [i for i, e in enumerate(sh.events) if e["guard"] == "touchdown_anterior"][0]
    assert sh.events[first]["from"] == "stance_posterior"
    assert sh.phases == ["stance_anterior", "flight", "stance_posterior", "double_stance", "stance_anterior", "flight"]
    assert sg.phases == sh.phases[:first + 1]
    assert [e["guard"] for e in sg.events] == [e["guard"] for e in sh.events[:first + 1]]
    assert np.max(np.abs(sg.z - sh.events[first]["x"][1:])) <= P_TOL


def _bounding_apex(bounding):
    """The apex after the posterior stance of the 1.2 m/s gait (BOUNDING_CASES[0]), from its
    posterior liftoff by the ballistic flight (t = yd / g): z = (y, theta, xd, thetad)."""
    policy = sm.policies.FixedTouchdown(anterior=0.20, posterior=0.26)
    stride = sm.ReturnMap(bounding, policy, **TOLS).evaluate(BOUNDING_CASES[0][3][0])
    y, th, xd, yd, thd = [e for e in stride.events if e["guard"] == "liftoff_posterior"][0]["x"][1:]
    t = yd / 9.81
    return np.array([y + yd * t - 0.5 * 9.81 * t * t, th + thd * t, xd, thd])


def test_bounding_apex_section_matches(bounding, gen_bounding):
    # The apex of the 1.2 m/s gait and states near it.
    policy = sm.policies.FixedTouchdown(anterior=0.20, posterior=0.26)
    apex = _bounding_apex(bounding)
    for dz in ([0, 0, 0, 0], [1e-3, -1e-3, 1e-3, -1e-2], [-1e-3, 1e-3, -1e-2, 1e-2]):
        assert sm.ReturnMap(bounding, policy, section="apex", **TOLS).evaluate(apex + dz).phases == \
            ["flight", "stance_anterior", "flight", "stance_posterior", "flight"]
        compare(bounding, gen_bounding, policy, "apex", apex + dz)


@pytest.mark.parametrize("z", [(0.5, 0.0, 1.0, 12.0), (0.36, 0.05, 1.2, 2.0), (0.42, -0.2, 0.8, -6.0)],
                         ids=["spin 12 rad/s", "slow pitch", "spin -6 rad/s"])
def test_spinning_flights_match(bounding, gen_bounding, z):
    # Flights from the apex with fast pitch rates: the pitch sweeps more than a turn over the
    # search horizon, where the interval bound of the generated touchdown and hip guards is
    # g + L thetad^2 (as the hand-written one), and the first crossing is a hip or a toe.
    compare(bounding, gen_bounding, _bounding_policy((0.20, 0.26), (0.0, 0.0)), "apex", z)


def test_a_fall_in_flight_is_found_at_the_same_time(bounding, gen_bounding):
    # A stride that ends in a flight with the posterior hip on the ground (a fall, 1.13 s
    # after the apex): the closed-form searches of the failure guards find it at the same
    # time, to root-finding rounding.
    policy = _bounding_policy((0.20, 0.26), (0.0, 0.0))
    errors = []
    for model in (bounding, gen_bounding):
        with pytest.raises(sm.FallError, match="hip_posterior_ground") as e:
            sm.ReturnMap(model, policy, section="apex", **TOLS)([0.45, 0.3, 1.5, -9.0])
        errors.append(e.value)
    assert errors[0].phase == errors[1].phase == "flight"
    assert errors[1].time == pytest.approx(errors[0].time, rel=0, abs=T_TOL)


def test_bounding_energy_matches(bounding, gen_bounding):
    policy = sm.policies.FixedTouchdown(anterior=0.20, posterior=0.26)
    Ph, Pg = sm.ReturnMap(bounding, policy), sm.ReturnMap(gen_bounding, policy)
    for z in BOUNDING_CASES[0][3]:
        # the same closed form (kinetic + gravity + the anterior spring, at rest length here)
        assert Pg.energy(z) == pytest.approx(Ph.energy(z), rel=1e-14)


def test_bounding_lift_refuses_what_the_hand_written_one_refuses(bounding, gen_bounding):
    # The anterior hip above the leg length: not an anterior touchdown state (seed eq. 13).
    policy = sm.policies.FixedTouchdown(anterior=0.20, posterior=0.26)
    z = [0.5, 0.0, 1.0, 0.0, 0.0]
    for model in (bounding, gen_bounding):
        with pytest.raises(sm.InvalidStateError):
            sm.ReturnMap(model, policy)(np.array(z))


# -- the gait workflow ---------------------------------------------------------------------
@pytest.mark.parametrize("which, speed, touchdown", [("slip", 2.9, 0.3), ("slip", 3.2, 0.3),
                                                     ("bounding", 1.2, (0.20, 0.26))])
def test_find_gait_on_the_generated_model_is_the_hand_written_gait(slip, bounding, gen_slip, gen_bounding, which,
                                                                   speed, touchdown):
    # The generated model in the gait workflow (its traits were declared with it). The
    # gait it finds is a fixed point of the hand-written map to find_gait's own residual
    # tolerance (1e-8; the maps agree to 1e-11), of the same phases, and its eigenvalues
    # are those of the hand-written DP at that point: DP agrees to 1e-9 column-wise, which
    # moves these simple, well-separated eigenvalues by less than 1e-7.
    hw, gen = (slip, gen_slip) if which == "slip" else (bounding, gen_bounding)
    gait = sm.find_gait(gen, forward_speed=speed, touchdown=touchdown)
    ref = sm.find_gait(hw, forward_speed=speed, touchdown=touchdown) if which == "slip" else None
    policy = gait.return_map.policy
    Ph = sm.ReturnMap(hw, policy, section=gait.return_map.section_name, **TOLS)
    assert np.max(np.abs(Ph(gait.z) - gait.z)) <= 1e-8
    assert gait.forward_speed == pytest.approx(speed, abs=1e-12)
    assert gait.phases == Ph.evaluate(gait.z).phases
    _, J = Ph.jacobian(gait.z)
    np.testing.assert_allclose(np.sort_complex(gait.eigenvalues), np.sort_complex(np.linalg.eigvals(J)),
                               rtol=0, atol=1e-7)
    if ref is not None:  # the SLIP's gait is unique at (speed, touchdown): the same point
        np.testing.assert_allclose(gait.z, ref.z, rtol=0, atol=1e-8)


# -- derivatives --------------------------------------------------------------------------
def _p(model, **slots):
    """The model's full parameter vector with internal slots set by name."""
    p = np.array(model.initial_p(), dtype=float)
    for k, v in slots.items():
        p[model.internal_index(k)] = v
    return p


def test_check_derivatives_passes_on_the_generated_slip(gen_slip):
    # Every generated Jacobian (fields, guards, rates, resets, energy, lift, projection,
    # DP and dP/dalpha) against central differences, at the bounds of check_derivatives
    # (its defaults: the differences' truncation and rounding floors).
    p = _p(gen_slip, touchdown_angle=0.3, toe_x=0.25, had_stance=1.0)
    states = {"flight": [(np.array([0.0, 1.2, 3.0, 0.5]), p), (np.array([0.1, 0.96, 3.1, -1.2]), p)],
              # leg compressed (l < l0) on both sides of the toe
              "stance": [(np.array([0.05, 0.95, 3.0, -0.5]), p), (np.array([0.45, 0.9, 2.8, 0.4]), p)]}
    report = sy.check_derivatives(gen_slip, states, sections={"apex": SLIP_STATES[:3]},
                                  policy=sm.policies.FixedTouchdown(angle=0.3))
    pieces = set(report)
    for expected in ("phase 'stance': df/dx", "phase 'stance': df/dp", "guard 'touchdown': reset Jacobian",
                     "guard 'liftoff': dh/dx", "section 'apex': DP", "section 'apex': dP/dalpha",
                     "phase 'flight': closed-form flow solves the field", "phase 'flight': flow Jacobian in x0",
                     "phase 'flight': flow Jacobian in p", "guard 'touchdown': |h''| over its curvature bound in 'flight'"):
        assert expected in pieces, f"{expected!r} not checked (checked: {sorted(pieces)})"


def test_check_derivatives_passes_on_the_generated_bounding(bounding, gen_bounding):
    # Stance legs compressed (l < l0 = 0.323 m) with hip torques, so that every term of
    # the stance fields is non-zero; the map under a policy with torques (dP/dtau too).
    x = np.array([0.0, 0.30, -0.02, 1.2, -0.1, -4.0])
    p = _p(gen_bounding, touchdown_anterior=0.2, touchdown_posterior=0.26, torque_anterior=0.5,
           torque_posterior=-0.4, toe_anterior=0.179, toe_posterior=-0.2233, had_anterior=1.0, had_posterior=1.0)
    x_air = np.array([0.0, 0.36, 0.03, 1.2, 0.2, -3.0])
    states = {"flight": [(x_air, p)], "stance_anterior": [(x, p)], "stance_posterior": [(x, p)],
              "double_stance": [(x, p), (x + np.array([0.01, -0.005, 0.01, 0.0, 0.0, 0.0]), p)]}
    policy = _bounding_policy((0.20, 0.26), (0.5, -0.4))
    sections = {"anterior_touchdown": [BOUNDING_CASES[0][3][0], BOUNDING_CASES[3][3][0], BOUNDING_CASES[5][3][0]],
                "apex": [_bounding_apex(bounding)]}
    report = sy.check_derivatives(gen_bounding, states, sections=sections, policy=policy)
    pieces = set(report)
    for expected in ("phase 'double_stance': df/dp", "guard 'touchdown_posterior': reset Jacobian",
                     "guard 'liftoff_anterior': dh/dx", "section 'anterior_touchdown': lift Jacobian in z",
                     "section 'anterior_touchdown': DP", "section 'anterior_touchdown': dP/dalpha",
                     "section 'apex': DP", "phase 'flight': flow Jacobian in x0", "phase 'flight': flow Jacobian in p",
                     "guard 'touchdown_anterior': |h''| over its curvature bound in 'flight'",
                     "guard 'hip_posterior_ground': |h''| over its curvature bound in 'flight'"):
        assert expected in pieces, f"{expected!r} not checked (checked: {sorted(pieces)})"
