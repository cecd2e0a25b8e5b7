"""Bad inputs refused at the door, one test per case (those of sweeps, stores, tuning and
gait search are in their own files): each asserts the refusal -- the exception type and
a message that names the argument and its value -- or the corrected result, with its
reason. The fuzz targets over the same calls are in test_robustness_inputs.py."""
import math
import pickle
import pickletools
import re

import numpy as np
import pytest

import stridemap as sm
from conftest import BOUNDING_TD, BOUNDING_Z
from test_robustness import names_argument

W = sm.studies.walking


def _named(info, name):
    assert names_argument(str(info.value), name), str(info.value)


# -- 11: accepted invalid input ----------------------------------------------------------

PASSIVE_SEED = sm.models.Pronking.passive().traits.seeds[0]


@pytest.mark.parametrize("name, value", [("leg_mass", 1.0), ("damping", 20.0), ("leg_inertia", 1e-3),
                                         ("leg_mass", -1.0)])
def test_passive_pronk_refuses_what_makes_it_lose_energy(name, value):
    with pytest.raises(ValueError, match=rf"^{name}: the passive pronk has {name} = 0") as info:
        sm.models.Pronking.passive(**{name: value})
    assert repr(value) in str(info.value)


def test_passive_pronk_with_leg_mass_would_lose_energy():
    # Why Pronking.passive(leg_mass=1.0) is refused: the passive seed conserves energy to
    # the integration tolerance (rtol 1e-12: 1e-9 relative), and the same stride with a
    # 1 kg leg loses the legs' kinetic energy at touchdown (docs/pronking.md: 1.2 % per
    # stride at 0.8 m/s with the default leg mass; far above the tolerance).
    z = np.asarray(PASSIVE_SEED.z, float)
    passive = sm.ReturnMap(sm.models.Pronking.passive(), None, rtol=1e-12, atol=1e-12)
    e0 = passive.energy(z)
    assert abs(passive.energy(passive(z)) - e0) <= 1e-9 * e0
    heavy = sm.ReturnMap(sm.models.Pronking(damping=0.0, leg_mass=1.0, leg_inertia=0.0), None,
                         rtol=1e-12, atol=1e-12)
    assert heavy.energy(z) - heavy.energy(heavy(z)) > 1e-4 * heavy.energy(z)
    # passive() still takes the other parameters, and a 0 for the passive ones
    m = sm.models.Pronking.passive(body_mass=12.0, leg_mass=0.0)
    assert m.parameters["body_mass"] == 12.0 and m.parameters["leg_mass"] == 0.0


@pytest.mark.parametrize("model", [sm.models.SLIP(mass=70.0), sm.models.Bounding(stiffness=7500.0),
                                   sm.models.Minitaur(mass=2.5), sm.models.Pronking(damping=15.0),
                                   sm.models.FiveBarLeg(0.11, 0.2, 0.02), sm.models.Terrain.step(0.3, 0.01)],
                         ids=lambda m: type(m).__name__)
def test_setstate_on_a_built_model_is_an_error(model):
    # pybind11 ignored a second initialisation: the model kept its parameters and said nothing
    name = type(model).__name__
    other = pickle.loads(pickle.dumps(model)).__getstate__()
    before = pickle.dumps(model)
    with pytest.raises(TypeError, match=rf"^{name}\.__setstate__: this {name} is already built"):
        model.__setstate__(other)
    assert pickle.dumps(model) == before      # unchanged


def test_setstate_on_a_new_object_still_builds_it():
    m = sm.models.Bounding.__new__(sm.models.Bounding)
    m.__setstate__(((20.0, 1.4, 0.28, 0.32, 7000.0, 9.81),))
    assert list(m.parameter_values) == [20.0, 1.4, 0.28, 0.32, 7000.0, 9.81]


@pytest.mark.parametrize("value", [10.0, 2.0, math.pi / 2, 1e300, 0.0, -0.1, float("nan")])
@pytest.mark.parametrize("call", [lambda xi: W.max_period_pace(7.73, xi), lambda xi: W.b_from_max_period(0.85, xi),
                                  lambda xi: W.max_period_pace_linear(20.0, 7.73, xi),
                                  lambda xi: W.max_period_pace_simulated(W.PaceRoll.collie2(), xi)],
                         ids=["max_period_pace", "b_from_max_period", "max_period_pace_linear",
                              "max_period_pace_simulated"])
def test_roll_limit_is_an_angle_below_pi_over_2(call, value):
    # xi_limit is a roll angle of the supporting legs in rad: at pi/2 they lie flat, so
    # max_period_pace(b, 10.0) (10 deg given in rad) is no limit at all
    with pytest.raises(ValueError, match=r"^xi_limit:"):
        call(value)


def test_max_period_pace_of_the_seed_and_the_degrees_hint():
    # (10): T = sqrt(32 xi_limit / b); Collie-2's b = 32 xi_limit / T_max^2 with 10 deg, 0.85 s
    b = W.b_from_max_period(0.85, np.radians(10))
    assert W.max_period_pace(b, np.radians(10)) == pytest.approx(0.85, rel=1e-15)
    with pytest.raises(ValueError, match=r"in degrees\? 10 deg is np.radians\(10\) = 0.1745 rad"):
        W.max_period_pace(b, 10.0)


# -- 11: no inf or NaN for finite inputs --------------------------------------------------

def test_design_inertia_is_28_where_the_quadratic_overflowed():
    # (28) with b = 0: I = m d^2 exactly (1 + sqrt(1) = 2, times 1/2). The quadratic's
    # discriminant d^4 k^2 T^4 overflowed for d = 1e80 and the rule returned inf.
    assert sm.models.Pronking.design_inertia(1.0, 1.0, 0.0, 1e80) == pytest.approx(1e160, rel=1e-15)
    # m / 2k = 5e-601 underflowed: T = 0 and the rule returned 0 for I = m d^2 = 1e-300
    assert sm.models.Pronking.design_inertia(1e300, 1e-300, 0.0, 1.0) == pytest.approx(1e-300, rel=1e-15)
    # Section V (test_pronking.py has the closed-form check): 0.81 kg m^2
    assert round(sm.models.Pronking.design_inertia(14000, 13, 20, 0.25), 2) == 0.81


@pytest.mark.parametrize("args", [(1.0, 1.0, 0.0, 1e200), (1e308, 1e308, 0.0, 1e308), (1e-308, 1e-308, 0.0, 1e-308)],
                         ids=["overflow", "overflow-all", "underflow"])
def test_design_inertia_out_of_range_is_refused(args):
    with pytest.raises(ValueError, match=r"^mass, half_hip_spacing: the design inertia") as info:
        sm.models.Pronking.design_inertia(*args)
    assert f"mass {args[1]:g} kg" in str(info.value)


def test_design_inertia_names_the_damping_ratio():
    # 2 b^2 / (m k) = 2e6 / 182000 = 10.989 > 1; the ratio, not a NaN discriminant, decides
    with pytest.raises(ValueError, match=r"^damping: too large: 2 b\^2 / \(m k\) = 10\.989"):
        sm.models.Pronking.design_inertia(14000, 13, 1000, 0.25)
    # an extreme but possible set (r = 0.8 once m k is formed without overflow)
    assert math.isfinite(sm.models.Pronking.design_inertia(1e300, 1e300, math.sqrt(0.4) * 1e300, 1e-100))


def test_flight_time_at_an_extreme_pitch_rate_is_refused_not_looped():
    # dt = 0.2 / |thetad0| = 2e-13 s: 5e13 samples of (29) over t_max = 10 s (it ran for hours)
    m = sm.models.Bounding()
    with pytest.raises(ValueError, match=r"^z0, t_max: bracketing the touchdown .* thetad0 = 1e\+12 rad/s"):
        sm.studies.bounding.determinant.flight_time(m, [0.32, 0.02, 1.2, 0.05, 1e12], 0.2)


@pytest.mark.parametrize("c", [1e300, -1e300])
def test_symmetric_law_refuses_an_overflowing_angle(c):
    g = sm.find_gait(sm.models.Bounding(), 1.2, BOUNDING_TD)
    law = sm.studies.bounding.determinant.symmetric_law(g.model, 0.2, -0.2, c)
    w0 = np.array([e for e in g.events if e["guard"] == "liftoff_posterior"][0]["x"][1:])
    with pytest.raises(ValueError, match=r"^c: the touchdown angle of \(33\)"):
        sm.studies.bounding.determinant.flight_map_determinant(g.model, w0, law)


@pytest.mark.parametrize("call, name", [
    (lambda: sm.studies.bounding.determinant.constant_law(1.6), "gamma_a"),
    (lambda: sm.studies.bounding.determinant.flight_time(sm.models.Bounding(), [0.32, 0.02, 1.2, 0.05, -4.7], -1e300), "gamma_a"),
    (lambda: sm.studies.bounding.determinant.symmetric_law(sm.models.Bounding(), math.pi / 2, -0.2, 0.5), "gamma_a_bar"),
    (lambda: sm.studies.bounding.FactoredMap(sm.find_gait(sm.models.Bounding(), 1.2, BOUNDING_TD), 0.3, posterior=-1e300),
     "posterior"),
], ids=["constant_law", "flight_time", "symmetric_law", "FactoredMap"])
def test_leg_angles_of_the_flight_map_are_in_range(call, name):
    # a touchdown angle from the vertical beyond +-pi/2 puts the toe above the hip
    with pytest.raises(ValueError, match=rf"^{name}: a leg angle from the vertical must lie in \(-pi/2, pi/2\)"):
        call()


@pytest.mark.parametrize("params", [(5e-324,) * 7, (1e200,) * 7], ids=["underflow", "overflow"])
def test_pace_roll_out_of_range_is_refused(params):
    # J = J1 + m1 p1^2 + m2 l1^2 underflowed to 0 (a = .../J divided by zero) or overflowed
    with pytest.raises(ValueError, match=r"^m1, p1, J1, l1, m2, p2, J2, gravity: "):
        W.PaceRoll(*params)


def test_swing_cubic_overflow_is_refused():
    tr = W.swing_trajectory(0.1, 0.3, 0.8)
    # theta'' is linear in t: finite at 1e300 (1.25e302), it overflows at 1.7e308
    for f, t, shown in ((tr.angle, 1e300, "1e+300"), (tr.velocity, 1e300, "1e+300"), (tr.acceleration, 1.7e308, "1.7e+308")):
        with pytest.raises(ValueError, match=rf"^t: the swing cubic overflows at t = {re.escape(shown)} s"):
            f(t)
    # inside the swing it is the cubic of (A20)-(A21): theta(0) = S / 2l
    assert tr.angle(0.0) == pytest.approx(0.1 / 0.6, rel=1e-15)


def test_friction_cone_overflow_is_refused():
    # |f_t| = sqrt(f_t^2) overflowed to inf for f_t = 1e300 and the cone test failed
    with pytest.raises(ValueError, match=r"^f, mu: the friction cone \(b\.2\) overflows"):
        sm.constrained.floor_conditions([1e300, 1e300], [0], [[1]], 0.5)
    r = sm.constrained.floor_conditions([1e10, 2e9], [0], [[1]], 0.5)   # |f_t| = 2e9 <= 0.5 * 1e10
    assert r.ok and r.friction_margin[0] == pytest.approx(3e9, rel=1e-15)


def test_raw_model_functions_refuse_an_overflowing_result():
    m = sm.models.Bounding()
    p = np.array(m.initial_p())
    with pytest.raises(ValueError, match=r"^x, p: the energy is not finite"):
        m.energy(1, [1e-308, -500.0, -1e-308, 1000.0, -1e-308, -1.7e308], p)
    with pytest.raises(ValueError, match=r"^x, p: the vector field is not finite"):
        m.vector_field(1, [1.7e308, -744.7, 1e-300, 1.7e308, -1000.0, 0.82], p)
    pp = np.array(sm.models.Pronking().initial_p())
    with pytest.raises(ValueError, match=r"^theta, gamma_b, gamma_f, p: \(D1, D2, D3\) is not finite"):
        sm.models.Pronking.angular_momentum_coefficients(1.7e308, -1.7e308, 1e-150, pp)


# -- 12: messages that name the argument and its value --------------------------------------

MODEL_PARAMETERS = [("SLIP", k) for k in ("mass", "stiffness", "leg_length", "gravity")] + \
    [("Bounding", k) for k in ("mass", "inertia", "hip_to_com", "leg_length", "stiffness", "gravity")] + \
    [("Minitaur", k) for k in ("mass", "inertia", "hip_spacing", "gravity", "start_x")] + \
    [("Pronking", k) for k in sm.studies.pronking.PRONKING_DEFAULTS]


@pytest.mark.parametrize("kind, name", MODEL_PARAMETERS, ids=[f"{k}-{n}" for k, n in MODEL_PARAMETERS])
@pytest.mark.parametrize("value", [10 ** 400, -10 ** 400], ids=["1e400", "-1e400"])
def test_an_int_beyond_the_float_range_is_a_value_error_naming_the_parameter(kind, name, value):
    with pytest.raises(ValueError, match=rf"^{name}: must be finite, got {str(value)[:10]}.*beyond the float range"):
        getattr(sm.models, kind)(**{name: value})


def test_model_check_messages_show_the_value():
    # std::to_string printed -1e-7 as -0.000000 and -1e300 with 300 digits
    for value, shown in ((-1e-7, "-1e-07"), (-1e300, "-1e+300")):
        with pytest.raises(ValueError, match=rf"^mass: must be finite and > 0, got {re.escape(shown)}$"):
            sm._core.Bounding(mass=value)


A, C, U, G = np.diag([1.3, 1.3, 0.02]), np.array([[0.0], [0.0], [1.0]]), [0.4], np.array([0.0, -12.753, 0.0])
E, H = np.array([[1.0, 0.0, -0.27], [0.0, 1.0, -0.23]]), np.array([0.38, -0.45])


@pytest.mark.parametrize("kw, name, shown", [
    (dict(A=A[None]), "A", "(1, 3, 3)"), (dict(A=2.0), "A", "()"), (dict(C=C.ravel()), "C", "(3,)"),
    (dict(u=[[0.4]]), "u", "(1, 1)"), (dict(g=G[:2]), "g", "(2,)"), (dict(E=E[0]), "E", "(3,)"),
    (dict(E=E[:, :2]), "E", "(2, 2)"), (dict(h=H[None]), "h", "(1, 2)"),
], ids=["A[None]", "A scalar", "C 1-D", "u 2-D", "g short", "E 1-D", "E short", "h 2-D"])
def test_constrained_shapes_are_checked_by_name(kw, name, shown):
    args = dict(A=A, C=C, u=U, g=G, E=E, h=H)
    args.update(kw)
    with pytest.raises(ValueError, match=rf"^{name}: expected .*got shape {re.escape(shown)}$"):
        sm.constrained.accelerations(**args)


@pytest.mark.parametrize("call", [
    lambda: sm.constrained.accelerations(A, None, U, G, E, H),
    lambda: sm.constrained.minimum_norm_torque(A, None, G, E, H, np.zeros(3)),
    lambda: sm.constrained.reduced_equation(A, None, G, E, np.zeros(3)),
], ids=["accelerations", "minimum_norm_torque", "reduced_equation"])
def test_constrained_C_none_is_a_type_error_naming_C(call):
    # C = None passed the Python check and reached pybind11's signature dump
    with pytest.raises(TypeError, match=r"^C: expected an array of real numbers, got None"):
        call()


def test_constrained_without_constraints_takes_an_empty_E():
    # m = 0 given as [] (it was "E: expected m x 3, got 0 x 1"): xdd = A^-1 (C u + g)
    xdd, f = sm.constrained.accelerations(A, C, U, G, [], [])
    np.testing.assert_allclose(xdd, np.linalg.solve(A, C @ U + G), rtol=1e-15)
    assert f.shape == (0,)


@pytest.mark.parametrize("normal, tangential, message", [
    ([10], [[1]], r"^normal: index 10 outside f \(length 3\)$"),
    ([0], [[5]], r"^tangential: index 5 outside f \(length 3\)$"),
    ([0], [[0]], r"^tangential: index 0 of f is used twice \(already in normal\)$"),
    ([0, 0], [[1], [2]], r"^normal: index 0 of f is used twice"),
    ([0], [[1, 2, 1]], r"^tangential: contact 0 has 3 tangential components \[1, 2, 1\], at most two$"),
    ([0, 1], [[2]], r"^tangential: expected one list of indices per contact, 2 \(one per entry of normal\), got 1$"),
])
def test_floor_conditions_name_normal_or_tangential(normal, tangential, message):
    with pytest.raises(ValueError, match=message):
        sm.constrained.floor_conditions([1.0, 0.2, 0.1], normal, tangential, 0.5)


@pytest.mark.parametrize("ax", ["x", 3, [1, 2], {}], ids=["str", "int", "list", "dict"])
def test_plot_axes_must_be_axes(ax):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    P = sm.ReturnMap(sm.models.Bounding(), sm.policies.FixedTouchdown(anterior=BOUNDING_TD[0], posterior=BOUNDING_TD[1]))
    traj = P.simulate(BOUNDING_Z, 1)
    try:
        with pytest.raises(TypeError, match=r"^ax: expected a matplotlib Axes") as info:
            sm.plotting.plot_trajectory(traj, ax=ax)
        assert repr(ax) in str(info.value) or "an entry 1" in str(info.value)
        with pytest.raises(TypeError, match=r"^ax: expected a matplotlib Axes or None"):
            sm.plotting.plot_eigenvalues([0.5], ax=ax)
        with pytest.raises(ValueError, match=r"^ax: an empty sequence of Axes"):
            sm.plotting.plot_trajectory(traj, ax=[])
        assert sm.plotting.plot_trajectory(traj, ax=plt.subplots()[1]).axes   # one Axes for all states
    finally:
        plt.close("all")


# -- 13: pickled parameters are plain floats ------------------------------------------------

MODELS = [sm.models.SLIP(mass=70.0), sm.models.Bounding(stiffness=7500.0), sm.models.Minitaur.step_down(0.01, 0.3),
          sm.models.Pronking(seed_mass_form=False, damping=15.0)]


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.name)
@pytest.mark.parametrize("protocol", range(2, pickle.HIGHEST_PROTOCOL + 1))
def test_pickles_hold_no_numpy_object(model, protocol):
    data = pickle.dumps(model, protocol=protocol)
    # no global of numpy (its dtype and array reconstructors) anywhere in the stream
    globals_ = [arg for op, arg, _ in pickletools.genops(data) if op.name in ("GLOBAL", "STACK_GLOBAL")]
    strings = [arg for op, arg, _ in pickletools.genops(data) if isinstance(arg, str)]
    assert not any("numpy" in str(g) for g in globals_) and not any(s.startswith("numpy") for s in strings)
    params = model.__getstate__()[0]
    assert type(params) is tuple and all(type(v) is float for v in params)
    m2 = pickle.loads(data)
    assert type(m2) is type(model) and list(m2.parameter_values) == list(model.parameter_values)


@pytest.mark.parametrize("cls, state, why", [
    (sm.models.SLIP, (np.array([80.0, 20000.0, 1.0, 9.81]),), r"the parameters must be a tuple of 4 floats, got array"),
    (sm.models.SLIP, ((80, 20000, 1, 9.81),), r"parameter 0 must be a float, got 80"),
    (sm.models.SLIP, ((80.0, 20000.0, 1.0, float("nan")),), r"parameter 3 must be finite, got nan"),
    (sm.models.Bounding, ((-20.0, 1.39, 0.276, 0.323, 7040.0, 9.81),), r"mass: must be finite and > 0, got -20"),
    (sm.models.Bounding, "state", r"expected a tuple, got 'state'"),
    (sm.models.Pronking, (tuple(sm.studies.pronking.PRONKING_DEFAULTS.values()), "yes"), r"entry 1 must be a bool"),
    (sm.models.Minitaur, ((2.3, 0.027, 0.43, 9.8, 0.0), None, sm.models.Terrain()), r"entry 1 must be a FiveBarLeg"),
], ids=["array", "int", "nan", "negative mass", "not a tuple", "mass form", "leg"])
def test_a_corrupt_state_is_a_value_error_naming_the_model(cls, state, why):
    obj = cls.__new__(cls)
    with pytest.raises(ValueError, match=rf"^state: invalid {cls.__name__} pickle state \(.*{why}"):
        obj.__setstate__(state)


# -- cases left to the owners of other modules (strict: these fail once fixed) ------------

def test_simulate_reports_the_real_sample_limit():
    P = sm.ReturnMap(sm.models.Bounding(), sm.policies.FixedTouchdown(anterior=BOUNDING_TD[0], posterior=BOUNDING_TD[1]))
    with pytest.raises(ValueError, match=r"max_samples = 1000\b"):
        P.simulate(BOUNDING_Z, 3, max_samples=1000)


@pytest.mark.xfail(strict=True, reason="the policy part of alpha (touchdown angles) is checked by no one: "
                                       "return_map.py or the core's policies")
def test_flight_map_refuses_a_touchdown_angle_of_minus_1e300():
    g = sm.find_gait(sm.models.Bounding(), 1.2, BOUNDING_TD)
    F = sm.studies.bounding.FactoredMap(g, 0.3)
    w = sm.studies.bounding.factored.G @ F.P1(g.z)
    alpha = F.flight.alpha.copy()
    alpha[-1] = -1e300
    with pytest.raises(ValueError, match=r"touchdown_posterior"):
        F.flight.jacobian(w, alpha)
