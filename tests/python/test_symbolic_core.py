"""stridemap.symbolic: a model declared in SymPy, generated, compiled, cached and run as an
ordinary model. The model is the rimless wheel (McGeer 1990; Tedrake, *Underactuated
Robotics*, ch. 4): a point mass at the hub of spokes of length l, 2 alpha apart, on a
slope gamma. theta is the stance spoke's angle from the vertical, positive downhill;
theta'' = (g / l) sin(theta); the next spoke lands at theta = gamma + alpha, where
theta -> theta - 2 alpha and omega -> cos(2 alpha) omega (angular momentum about the new
contact). The section is the state just after a collision, z = omega+. Energy
conservation over the roll from gamma - alpha to gamma + alpha gives the speed map
omega_{k+1} = cos(2 alpha) sqrt(omega_k^2 + c), c = 4 (g / l) sin(alpha) sin(gamma), whose
fixed point is omega* = cot(2 alpha) sqrt(c) and whose derivative there is
cos(2 alpha) omega* / sqrt(omega*^2 + c) = cos^2(2 alpha).

One cache directory per test session (a temporary one); the first build compiles the
package's pybind11 module and the wheel, each later model its own code only.
"""
import functools
import json
import os
import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

sp = pytest.importorskip("sympy")

import stridemap as sm  # noqa: E402
from stridemap import symbolic as sy  # noqa: E402
from stridemap.symbolic import build as sybuild  # noqa: E402

HERE = Path(__file__).resolve().parent
# The strides are integrated at rtol = atol = 1e-12: P(z) is exact to ~1e-12, and the fixed
# point's error is that over 1 - DP >= 1 - cos^2(2 alpha) >= 1/4 here, so 1e-10 is a margin
# of ~25; the variational equations carry DP to the same ~1e-12.
ACCURATE = dict(rtol=1e-12, atol=1e-12)


def wheel(name="RimlessWheel", factor=None):
    """The rimless wheel as a user declares it; ``factor`` replaces the collision's
    cos(2 alpha) (an edited expression)."""
    m = sy.ModelBuilder(name, doc="The rimless wheel on a slope (McGeer 1990).")
    th, w = m.states(("theta", "rad"), ("omega", "rad/s"))
    l, alpha, gamma, g = m.parameters(("l", 1.0, "m", "positive"), ("alpha", sp.pi / 8, "rad", (0, sp.pi / 4)),
                                      ("gamma", 0.08, "rad"), ("g", 9.81, "m/s^2", "positive"))
    m.phase("roll", {th: w, w: g / l * sp.sin(th)})
    m.guard("collision", phase="roll", to="roll", expr=th - (gamma + alpha), direction=+1,
            reset={th: th - 2 * alpha, w: (sp.cos(2 * alpha) if factor is None else factor) * w})
    m.failure("stalled", phase="roll", expr=w, direction=-1, status="fell")
    m.section("collision", after="collision", coordinates=[w], lift={th: gamma - alpha, w: w})
    m.energy(l ** 2 * w ** 2 / 2 + g * l * sp.cos(th))      # per unit mass
    ws = float(np.sqrt(4 * 9.81 * np.sin(np.pi / 8) * np.sin(0.08)))   # cot(pi/4) = 1
    m.traits(forward_speed="omega", nominal_phases=[("roll",)], trivial_eigenvalues=(),
             seeds=[(ws, (), (ws,), (1.0, float(np.pi / 8), 0.08, 9.81))], free_coordinates={"omega": (0.5, 2.0)})
    return m


def closed_form(l, alpha, gamma, g):
    c = 4 * g / l * np.sin(alpha) * np.sin(gamma)
    return np.sqrt(c) / np.tan(2 * alpha), c


# Each rolls: its omega* clears the top of the roll, omega*^2 > 2 (g / l) (1 - cos(alpha - gamma))
# (Tedrake, sec. 4.2.1); the slower wheels of a shallower slope stall instead.
PARAMETERS = [dict(l=1.0, alpha=np.pi / 8, gamma=0.08, g=9.81),
              dict(l=0.8, alpha=np.pi / 10, gamma=0.10, g=9.81),
              dict(l=1.5, alpha=np.pi / 12, gamma=0.12, g=3.71)]


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    d = tmp_path_factory.mktemp("stridemap-cache")
    old = os.environ.get("STRIDEMAP_CACHE_DIR")
    os.environ["STRIDEMAP_CACHE_DIR"] = str(d)
    yield d
    if old is None:
        del os.environ["STRIDEMAP_CACHE_DIR"]
    else:
        os.environ["STRIDEMAP_CACHE_DIR"] = old


@pytest.fixture(scope="module")
def Wheel(cache):
    return wheel().build()


@pytest.mark.parametrize("params", PARAMETERS, ids=["default", "alpha=pi/10", "mars"])
def test_the_rolling_fixed_point_and_its_multiplier_are_the_closed_forms(Wheel, params):
    model = Wheel(**params)
    assert isinstance(model, sm.models.HybridSystem) and model.name == "RimlessWheel"
    P = sm.ReturnMap(model, **ACCURATE)           # the default section from the traits
    w, c = closed_form(**params)
    a = params["alpha"]
    assert w ** 2 > 2 * params["g"] / params["l"] * (1 - np.cos(a - params["gamma"]))
    z = np.array([1.25 * w])
    assert abs(P(z)[0] - np.cos(2 * a) * np.sqrt(z[0] ** 2 + c)) <= 1e-11   # the speed map itself
    fp = sm.fixed_point(P, [1.3 * w], tol=1e-12)
    assert abs(fp.z[0] - w) <= 1e-10
    _, J = P.jacobian(fp.z)
    assert abs(J[0, 0] - np.cos(2 * a) * w / np.sqrt(w ** 2 + c)) <= 1e-9
    assert abs(J[0, 0] - np.cos(2 * a) ** 2) <= 1e-9


def test_the_generic_workflows_run_it_unchanged(Wheel):
    model = Wheel()
    w0, _ = closed_form(**PARAMETERS[0])
    g = sm.find_gait(model, w0, (), tol=1e-12, **ACCURATE)     # from the seed
    assert abs(g.z[0] - w0) <= 1e-10 and g.phases == ["roll"]
    # the multiplier cos^2(2 alpha) = 1/2; no trivial eigenvalue (z is the speed alone)
    assert abs(g.eigenvalues[0] - 0.5) <= 1e-9 and g.nontrivial_spectral_radius < 1
    # the declared energy at the lifted state (theta = gamma - alpha), per unit mass
    assert abs(g.energy - (w0 ** 2 / 2 + 9.81 * np.cos(0.08 - np.pi / 8))) <= 1e-10
    # 1.5 rolls; 0.9 stalls before the top (0.9^2 < 2 g (1 - cos(alpha - gamma)) = 0.952) and
    # rolls back: "fell", as does a wheel started backwards
    Z1, status = sm.ReturnMap(model, **ACCURATE).batch(np.array([[1.5], [0.9], [-0.5]]))
    assert [sm.STATUS[int(s)] for s in status] == ["ok", "fell", "fell"]
    assert abs(Z1[0, 0] - np.cos(np.pi / 4) * np.sqrt(1.5 ** 2 + closed_form(**PARAMETERS[0])[1])) <= 1e-11



def test_a_simulation_without_a_horizontal_position_keeps_its_angles(Wheel):
    # simulate joins the state named "x" across strides; the wheel has none, so its
    # stance angle restarts at gamma - alpha every stride and stays in
    # [gamma - alpha, gamma + alpha] (the collision's angle), up to the event tolerance
    model = Wheel()
    w0, _ = closed_form(**PARAMETERS[0])
    traj = sm.ReturnMap(model, **ACCURATE).simulate([w0], strides=3, dense_dt=1e-2)
    th, a, gam = traj.x[:, 0], np.pi / 8, 0.08
    assert th.min() >= gam - a - 1e-9 and th.max() <= gam + a + 1e-9
    assert np.sum(np.isclose(th, gam - a, atol=1e-12)) >= 3     # one restart per stride

def _speed_error(P, x):
    a = P.alpha.copy()
    a[P.alpha_names.index("gamma")] = x[0]
    return (sm.fixed_point(P, [1.2], alpha=a, tol=1e-12).z[0] - 1.2) ** 2


def test_control_tuning_and_basins_run_it_unchanged(Wheel):
    P = sm.ReturnMap(Wheel(), **ACCURATE)
    w0, _ = closed_form(**PARAMETERS[0])
    # stride-to-stride control of the slope: the LQR gain of the 1-D map, its closed loop
    # iterated from a few speeds back to the gait
    lqr = sm.StrideLqr(P, [w0], inputs=["gamma"])
    conv, status, strides, Z = sm.basin.sampling.iterate(sm.maps.ClosedLoop(lqr), np.array([[1.2], [1.5], [1.0]]))
    assert conv.all() and (status == 0).all()
    # the slope whose rolling speed is 1.2 rad/s: sin(gamma) = 1.2^2 / (4 g sin(alpha)) (cot(pi/4) = 1)
    r = sm.tune(functools.partial(_speed_error, P), [0.08], [(0.05, 0.2)])
    # BOBYQA stops at xtol = 1e-8 (relative) on a quadratic objective: 1e-6 is a wide margin
    assert abs(r.x[0] - np.arcsin(1.2 ** 2 / (4 * 9.81 * np.sin(np.pi / 8)))) <= 1e-6


def test_check_derivatives_passes_and_finds_a_wrong_jacobian(Wheel, monkeypatch):
    model = Wheel(l=0.9, gamma=0.1)
    rep = sy.check_derivatives(model, {"roll": [(0.1, 1.0), (-0.2, 0.5)]}, sections={"collision": [[1.0], [1.3]]})
    for piece in ("phase 'roll': df/dx", "phase 'roll': df/dp", "guard 'collision': reset Jacobian",
                  "guard 'stalled': dh/dx", "energy in 'roll': dE/dp", "section 'collision': lift Jacobian in p",
                  "section 'collision': projection Jacobian in p", "section 'collision': DP",
                  "section 'collision': dP/dalpha"):
        assert piece in rep and rep[piece][0] <= rep[piece][1]
    host = sybuild.host()
    right = host._probe_jacobians

    def wrong(m, ph, x, p):
        fx, fp = right(m, ph, x, p)
        fx[1, 0] *= 1.001
        return fx, fp
    monkeypatch.setattr(host, "_probe_jacobians", wrong)
    with pytest.raises(sy.DerivativeError, match=r"^phase 'roll': df/dx: entry \(1, 0\)"):
        sy.check_derivatives(model, {"roll": [(0.1, 1.0)]})


def test_check_derivatives_on_a_built_in_model(cache):
    slip = sm.models.SLIP()
    p_stance = np.array([80.0, 2e4, 1.0, 9.81, 0.3, 0.2, 1.0])
    rep = sy.check_derivatives(slip, {"flight": [(0.0, 1.1, 3.0, 0.5)], "stance": [((0.1, 0.95, 3.0, -0.5), p_stance)]},
                               sections={"apex": [[1.0, 3.0]]}, policy=sm.policies.FixedTouchdown(angle=0.3))
    assert "guard 'touchdown': reset Jacobian" in rep and "section 'apex': dP/dalpha" in rep


def test_a_second_process_loads_from_the_cache_without_compiling(Wheel, cache, tmp_path):
    model = Wheel(gamma=0.09)
    P = sm.ReturnMap(model, **ACCURATE)
    z = np.array([1.1])
    (tmp_path / "map.pkl").write_bytes(pickle.dumps(P))
    child = textwrap.dedent(f"""
        import json, pickle, subprocess, sys, time
        def refused(*args, **kwargs):
            raise AssertionError(f"a process was started: {{args[0] if args else kwargs}}")
        subprocess.Popen = refused          # no compiler, no process of any kind
        import numpy as np
        sys.path.insert(0, {str(HERE)!r})
        from test_symbolic_core import wheel
        from stridemap.symbolic import build
        m = wheel()
        t0 = time.perf_counter()
        W = m.build()
        t1 = time.perf_counter()
        P = pickle.load(open({str(tmp_path / 'map.pkl')!r}, "rb"))   # a map of the wheel, from its definition
        z = np.array([1.1])
        print(json.dumps(dict(load=t1 - t0, compiled=build.COMPILED, z=P(z).tobytes().hex(),
                              same=type(P.model) is W)))
    """)
    env = dict(os.environ, STRIDEMAP_SYMBOLIC_NO_COMPILE="1")
    r = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["compiled"] == [] and out["same"]
    assert bytes.fromhex(out["z"]) == P(z).tobytes()     # bitwise: the same compiled code, the same stride


def test_an_edited_expression_is_a_new_key_built_once_by_concurrent_processes(Wheel, cache):
    # two processes build the edited wheel (collision factor 7/10) at once: one compiles
    # it (under the key's lock), the other waits and loads it; both get the new map.
    child = textwrap.dedent(f"""
        import json, sys
        import numpy as np
        import sympy as sp
        sys.path.insert(0, {str(HERE)!r})
        from test_symbolic_core import wheel
        from stridemap.symbolic import build
        import stridemap as sm
        W = wheel(factor=sp.Rational(7, 10)).build()
        P = sm.ReturnMap(W(), rtol=1e-12, atol=1e-12)
        print(json.dumps(dict(compiled=build.COMPILED, z=float(P(np.array([1.0]))[0]), library=W.library)))
    """)
    procs = [subprocess.Popen([sys.executable, "-c", child], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True) for _ in range(2)]
    outs = []
    for p in procs:
        o, e = p.communicate(timeout=300)
        assert p.returncode == 0, e
        outs.append(json.loads(o.strip().splitlines()[-1]))
    compiled = [o["compiled"] for o in outs]
    assert sorted(len(c) for c in compiled) == [0, 1], compiled     # compiled once, the host module not again
    assert "rimlesswheel_" in (compiled[0] + compiled[1])[0]
    assert outs[0]["library"] == outs[1]["library"] != Wheel.library
    c = closed_form(**PARAMETERS[0])[1]
    for o in outs:
        assert abs(o["z"] - 0.7 * np.sqrt(1.0 + c)) <= 1e-11
    # the unchanged declaration in this process builds nothing and is the same class
    n = len(sybuild.COMPILED)
    assert wheel().build() is Wheel and len(sybuild.COMPILED) == n


def test_pickling_rebuilds_the_model_from_its_definition(Wheel):
    model = Wheel(l=1.2, alpha=0.3)
    m2 = pickle.loads(pickle.dumps(model))
    assert type(m2) is Wheel and list(m2.parameter_values) == list(model.parameter_values)
    z = np.array([0.9])
    P, P2 = sm.ReturnMap(model, **ACCURATE), sm.ReturnMap(m2, **ACCURATE)
    assert P(z).tobytes() == P2(z).tobytes()
    assert pickle.loads(pickle.dumps(P))(z).tobytes() == P(z).tobytes()
    d = Wheel.definition["model"]
    assert sy.ModelBuilder.from_definition(d).definition() == d


def test_parameters_are_checked(Wheel):
    with pytest.raises(ValueError, match="^l: must be finite and > 0"):
        Wheel(l=-1.0)
    with pytest.raises(ValueError, match=r"^alpha: must be finite and in \(0.0, 0.785"):
        Wheel(alpha=1.0)
    with pytest.raises(TypeError, match="unknown parameter 'mass'"):
        Wheel(mass=1.0)
    P = sm.ReturnMap(Wheel(), **ACCURATE)
    _, status = P.batch(np.array([[1.0]]), np.array([[1.0, 1.0, 0.08, 9.81]]))
    assert sm.STATUS[int(status[0])] == "invalid_parameter"      # check_parameters in the core


# -- errors, each naming its piece --------------------------------------------------------------

def _base():
    m = sy.ModelBuilder("W")
    th, w = m.states("theta", "omega")
    (g,) = m.parameters(("g", 9.81))
    return m, th, w, g


def test_an_unknown_symbol_is_named():
    with pytest.raises(sy.ModelError, match=r"^name: expected a C\+\+ identifier .* got 'class'"):
        sy.ModelBuilder("class")
    m, th, w, g = _base()
    with pytest.raises(sy.ModelError, match=r"^phase 'roll', domega/dt: unknown symbol k in"):
        m.phase("roll", {th: w, w: -sp.Symbol("k") * th})
    with pytest.raises(sy.ModelError, match=r"^guard 'hit': unknown function f"):
        m.guard("hit", phase="roll", expr=sp.Function("f")(th))


def test_guards_must_be_watched_and_target_phases_exist():
    m, th, w, g = _base()
    m.phase("roll", {th: w, w: -g * th})
    m.guard("hit", phase="fly", expr=th)
    with pytest.raises(sy.ModelError, match=r"^guard 'hit': no phase 'fly' watches it"):
        m.check()
    m, th, w, g = _base()
    m.phase("roll", {th: w, w: -g * th})
    m.guard("hit", phase=[], expr=th)
    with pytest.raises(sy.ModelError, match=r"^guard 'hit': no phase watches it"):
        m.build()
    m, th, w, g = _base()
    m.phase("roll", {th: w, w: -g * th})
    m.guard("hit", phase="roll", to="fly", expr=th)
    with pytest.raises(sy.ModelError, match=r"^guard 'hit': the target phase 'fly' does not exist"):
        m.build()


def test_resets_of_the_wrong_size_or_naming_a_non_state():
    m, th, w, g = _base()
    with pytest.raises(sy.ModelError, match=r"^guard 'hit': the reset has 1 entries, the model has 2 states"):
        m.guard("hit", phase="roll", expr=th, reset=[-w])
    with pytest.raises(sy.ModelError, match=r"^guard 'hit2', reset: 'g' is a physical parameter"):
        m.guard("hit2", phase="roll", expr=th, reset={g: 1.0})
    with pytest.raises(sy.ModelError, match=r"^guard 'hit3', reset: 'q' is not a state or an internal slot"):
        m.guard("hit3", phase="roll", expr=th, reset={sp.Symbol("q"): 1.0})


def test_a_section_that_cannot_be_lifted():
    m, th, w, g = _base()
    with pytest.raises(sy.ModelError, match=r"^section 'after_hit' cannot be lifted: the lift gives no value for "
                                            r"theta"):
        m.section("after_hit", after="hit", coordinates=[w], lift={w: w})
    with pytest.raises(sy.ModelError, match=r"^section 'after_hit': the lift of theta uses the state omega"):
        m.section("after_hit", after="hit", coordinates=[("speed", w ** 2)], lift={th: w, w: sp.Symbol("speed")})


def test_a_lift_whose_state_is_not_on_its_coordinates():
    m, th, w, g = _base()
    m.phase("roll", {th: w, w: -g * sp.sin(th)})
    m.guard("hit", phase="roll", expr=th, reset={th: -th})
    m.section("after_hit", after="hit", coordinates=[("energy", w ** 2 / 2 - g * sp.cos(th))],
              lift={th: 0, w: sp.sqrt(sp.Symbol("energy") + g)})       # should be sqrt(2 (energy + g))
    with pytest.raises(sy.ModelError, match=r"^section 'after_hit': the coordinates of the lifted state are not z: "
                                            r"coordinate energy"):
        m.check()


def test_a_missing_compiler_says_what_to_install(cache, monkeypatch):
    monkeypatch.setenv("CXX", "/nonexistent/c++")
    with pytest.raises(sy.CompilerNotFoundError, match=r"scripts/setup.sh.*apt-get install g\+\+ cmake"):
        wheel("NoCompiler").build()


class Broken(sp.Function):
    """A user function whose C++ names a function that does not exist."""

    def _cxxcode(self, printer):
        return f"no_such_function({printer._print(self.args[0])})"

    def fdiff(self, argindex=1):
        return sp.cos(self.args[0])


def test_a_compile_failure_shows_the_first_error_and_the_generated_file(cache):
    m = wheel("BrokenWheel")
    th, w = m._states[0][0], m._states[1][0]
    m._phases.clear()
    m.phase("roll", {th: w, w: Broken(th)})
    with pytest.raises(sy.CompileError, match=r"no_such_function") as e:
        m.build()
    assert e.value.source.endswith("BrokenWheel.cpp") and Path(e.value.source).is_file()
    assert "error" in e.value.first_error and str(e.value.source) in str(e.value)


def test_a_mechanical_phase_solves_its_mass_matrix(cache):
    """A pendulum (mass m, length l) hanging from a cart (mass M) on a frictionless rail,
    given as M(q) qdd = forces: z = (xd, phid) each time the pendulum swings down through
    the vertical, after having swung up through it once (an internal slot set by a reset,
    read by the section's ``when``). The horizontal momentum (M + m) xd + m l cos(phi) phid
    and the energy are conserved and, at phi = 0, fix (xd, phid) (the other root has
    phid > 0, swinging up), so every state is a fixed point: P(z) = z."""
    b = sy.ModelBuilder("CartPendulum")
    x, phi, xd, phid = b.states(("x", "m"), ("phi", "rad"), ("xd", "m/s"), ("phid", "rad/s"))
    M, m, l, g = b.parameters(("M", 2.0, "kg", "positive"), ("m", 0.5, "kg", "positive"),
                              ("l", 0.7, "m", "positive"), ("g", 9.81, "m/s^2", "positive"))
    (half,) = b.internal(("half", 0.0))
    c, s = sp.cos(phi), sp.sin(phi)
    b.mechanical_phase("swing", q=[x, phi], qd=[xd, phid], M=[[M + m, m * l * c], [m * l * c, m * l ** 2]],
                       forces=[m * l * s * phid ** 2, -m * g * l * s])
    b.guard("up", phase="swing", expr=phi, direction=+1, reset={half: 1})
    b.guard("down", phase="swing", expr=phi, direction=-1)
    b.section("bottom", after="down", coordinates=[xd, phid], lift={x: 0, phi: 0, xd: xd, phid: phid, half: 0},
              when=half - sp.Rational(1, 2))
    b.energy((M + m) * xd ** 2 / 2 + m * l * c * xd * phid + m * l ** 2 * phid ** 2 / 2 - m * g * l * c)
    b.traits(forward_speed="xd", trivial_eigenvalues=(1.0, 1.0))
    Cart = b.build()
    model = Cart()
    P = sm.ReturnMap(model, **ACCURATE)
    for z in ([0.3, -2.0], [-0.1, -1.2]):
        st = P.evaluate(z)
        # the invariants hold the state to the integration error, ~1e-12 per stride
        assert np.max(np.abs(st.z - z)) <= 1e-10
        # "down" at t = 0 (the start, refused by ``when``: half = 0), "up", then "down" ends it
        assert [e["guard"] for e in st.events] == ["down", "up", "down"] and st.events[0]["time"] == 0.0
    rep = sy.check_derivatives(model, {"swing": [(0.1, 0.4, 0.3, -1.0), ((0.0, -0.3, -0.2, 2.0),
                                                                          np.r_[model.parameter_values, 1.0])]},
                               sections={"bottom": [[0.3, -2.0]]})
    assert "phase 'swing': df/dp" in rep and "guard 'up': reset Jacobian" in rep
    # what an instance pickles reads back as the same definition (a worker's rebuild)
    d = Cart.definition["model"]
    assert sy.ModelBuilder.from_definition(d).definition() == d


def _fixed_speed(P, gamma):
    a = P.alpha.copy()
    a[P.alpha_names.index("gamma")] = gamma
    return dict(omega=sm.fixed_point(P, [1.2], alpha=a, tol=1e-12).z[0])


def test_a_sweep_on_dask_workers_rebuilds_the_model_from_its_pickle(Wheel, cache):
    distributed = pytest.importorskip("distributed")
    P = sm.ReturnMap(Wheel(), **ACCURATE)
    gammas = np.array([0.08, 0.1])
    with distributed.Client(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as client:
        ds = sm.sweep.run(functools.partial(_fixed_speed, P), dict(gamma=gammas), client=client, progress=False)
    assert list(ds["status"].values) == [0, 0]
    for w, gm in zip(ds["omega"].values, gammas):
        assert abs(w - closed_form(1.0, np.pi / 8, gm, 9.81)[0]) <= 1e-10


def test_a_multi_phase_model_matches_the_hand_written_slip(cache):
    """Two phases, a touchdown reset writing internal slots, a marker (apex) ending the
    section when a slot says a stance happened, a failure watched in both phases and a
    lift domain: the SLIP as a user declares it, against the built-in C++ SLIP."""
    b = sy.ModelBuilder("SymbolicSLIP")
    x, y, xd, yd = b.states(("x", "m"), ("y", "m"), ("xd", "m/s"), ("yd", "m/s"))
    m, k, l0, g = b.parameters(("mass", 80.0, "kg", "positive"), ("stiffness", 2e4, "N/m", "positive"),
                               ("leg_length", 1.0, "m", "positive"), ("gravity", 9.81, "m/s^2", "positive"))
    td, toe, had = b.internal(("touchdown_angle", 0.0), ("toe_x", 0.0), ("had_stance", 0.0))
    b.phase("flight", {x: xd, y: yd, xd: 0, yd: -g}, timeout="no_touchdown")
    leg = sp.sqrt((x - toe) ** 2 + y ** 2)
    F = k * (l0 - leg)
    b.phase("stance", {x: xd, y: yd, xd: F * (x - toe) / (m * leg), yd: F * y / (m * leg) - g}, timeout="no_liftoff")
    b.guard("touchdown", phase="flight", to="stance", expr=y - l0 * sp.cos(td), reset={toe: x + l0 * sp.sin(td), had: 1})
    b.guard("liftoff", phase="stance", to="flight", expr=l0 - leg)
    b.guard("apex", phase="flight", expr=yd)
    b.failure("fall", phase=["flight", "stance"], expr=y, status="fell")
    b.section("apex", after="apex", coordinates=[y, xd], lift={x: 0, y: y, xd: xd, yd: 0, toe: 0, had: 0},
              when=had - sp.Rational(1, 2), domain=[y])
    b.traits(forward_speed="xd", gait_parameters=("touchdown_angle",), nominal_phases=[("flight", "stance")])
    model = b.build()()
    policy = sm.policies.FixedTouchdown(angle=0.3)       # the default policy of touchdown_* slots, too
    assert model.traits.policy((0.3,)).build is not None
    P = sm.ReturnMap(model, policy, **ACCURATE)
    P0 = sm.ReturnMap(sm.models.SLIP(), policy, **ACCURATE)
    for z in ([1.0, 3.0], [1.1, 2.5]):
        z1, J, Ja = P.parameter_jacobian(z)
        r1, RJ, RJa = P0.parameter_jacobian(z)
        # the same equations integrated by the same method at 1e-12: they agree to rounding
        assert np.max(np.abs(z1 - r1)) <= 1e-12
        assert np.max(np.abs(J - RJ)) <= 1e-10 and np.max(np.abs(Ja - RJa)) <= 1e-10
        events = [e["guard"] for e in P.evaluate(z).events]
        assert events == [e["guard"] for e in P0.evaluate(z).events] and events[-3:] == ["touchdown", "liftoff", "apex"]
    with pytest.raises(sm.InvalidStateError, match=r"section 'apex': z is outside the domain \(y > 0\)"):
        P([-0.1, 3.0])


def test_a_rebuilt_core_changes_the_keys(monkeypatch):
    # A model library links the core and shares its classes' layout with stridemap._core:
    # a core rebuilt under the same version number must not load a library built against
    # another, so the digest of the installed core (library and headers) is in both keys.
    from stridemap.symbolic import build as b
    cxx = b.compiler()
    before = (b.definition_key("text", "generator"), b._identity(b._toolchain(), cxx, b.cache_dir()))
    monkeypatch.setattr(b, "_core_digest", lambda root: "another core")
    after = (b.definition_key("text", "generator"), b._identity(b._toolchain(), cxx, b.cache_dir()))
    assert before[0] != after[0]
    assert before[1]["core"] != after[1]["core"] == "another core"


def test_a_stick_figure_in_expressions_is_drawn_and_pickles(Wheel, tmp_path):
    # The drawing of a generated model comes from its traits, as expressions of its own
    # symbols: the stance toe at the origin, the hub at l (sin theta, cos theta), the next
    # spoke's toe 2 alpha behind (its formula reads a parameter, so the p indexing is tested).
    import pickle

    import matplotlib.pyplot as plt
    from PIL import Image

    b = wheel()
    th, l, alpha = sp.symbols("theta l alpha")
    hub = (l * sp.sin(th), l * sp.cos(th))
    b.traits(**b._traits, drawing=sy.Drawing(
        points={"toe": (0, 0), "hub": hub,
                "next_toe": (hub[0] - l * sp.sin(th - 2 * alpha), hub[1] - l * sp.cos(th - 2 * alpha))},
        segments=[("toe", "hub", "next_toe")], toes=("toe", "next_toe")))
    model = b.build()(l=0.8)
    traj = sm.ReturnMap(model, **ACCURATE).simulate([1.2], strides=2, dense_dt=1e-2)
    anim = sm.plotting.animate(traj, model, fps=10)
    drawn = {ln.get_gid()[4:]: ln.get_xydata()[0] for ln in anim.ax.lines
             if (ln.get_gid() or "").startswith("toe:")}
    t0, a = traj.x[0, 0], np.pi / 8
    assert abs(t0 - (0.08 - a)) <= 1e-12                       # the lift: theta = gamma - alpha
    want = {"toe": (0.0, 0.0),
            "next_toe": (0.8 * (np.sin(t0) - np.sin(t0 - 2 * a)), 0.8 * (np.cos(t0) - np.cos(t0 - 2 * a)))}
    assert set(drawn) == set(want)
    for k, xy in want.items():
        np.testing.assert_allclose(drawn[k], xy, atol=1e-12, rtol=0, err_msg=k)
    frames = len(anim.frame_times)
    assert frames == int(np.floor((traj.t[-1] - traj.t[0]) * 10 * (1 + 1e-9))) + 1
    path = sm.plotting.save_animation(anim, tmp_path / "wheel.gif", dpi=30)
    with Image.open(path) as im:
        assert im.n_frames == frames
    plt.close(anim.ax.figure)
    # the point functions hold text: the traits' drawing pickles and gives the same points
    d = sm.maps.traits.drawing_of(model)
    d2 = pickle.loads(pickle.dumps(d))
    x, p = traj.x[5], np.asarray(model.initial_p())
    for name in ("hub", "next_toe"):
        np.testing.assert_array_equal(d.point(name, x, p, "roll"), d2.point(name, x, p, "roll"))
    with pytest.raises(sy.ModelError, match="drawing point 'bad'.*unknown symbol.*zeta"):
        b.traits(**{k: v for k, v in b._traits.items() if k != "drawing"},
                 drawing=sy.Drawing(points={"bad": (sp.Symbol("zeta"), 0)}))
        b.build()


def toss(name="Toss"):
    """A ball tossed over the floor: a ballistic fall (closed form), a bounce into a second
    ballistic phase whose guard is a square root of the position (integrated numerically:
    the curvature bound's interval enclosure takes no roots of time), then a phase with
    linear drag (accelerations that depend on the state: numerically) up to the apex,
    where the stride ends. z = (y, xd) at the apex."""
    m = sy.ModelBuilder(name)
    x, y, xd, yd = m.states(("x", "m"), ("y", "m"), ("xd", "m/s"), ("yd", "m/s"))
    g, c = m.parameters(("g", 9.81, "m/s^2", "positive"), ("c", 0.5, "1/s", "positive"))
    m.phase("fall", {x: xd, y: yd, xd: 0, yd: -g})
    m.phase("rise", {x: xd, y: yd, xd: 0, yd: -g})
    m.phase("drag", {x: xd, y: yd, xd: -c * xd, yd: -g - c * yd})
    m.guard("land", phase="fall", expr=y, to="rise", reset={yd: -yd})
    m.guard("far", phase="rise", expr=sp.sqrt(x ** 2 + 1) - 2, direction=+1, to="drag")
    m.guard("top", phase="drag", expr=yd, to="fall")
    m.failure("floor", phase=["rise", "drag"], expr=y + 0.1)   # 0.1 m below the floor: a lost ball
    m.section("apex", after="top", coordinates=[y, xd], lift={x: 0, y: y, xd: xd, yd: 0})
    return m


def _toss_stride_scipy(z, g=9.81, c=0.5):
    """The toss stride integrated by scipy (DOP853, rtol 1e-12), phase by phase."""
    from scipy.integrate import solve_ivp
    ball = lambda t, s: [s[2], s[3], 0.0, -g]                          # noqa: E731
    drag = lambda t, s: [s[2], s[3], -c * s[2], -g - c * s[3]]         # noqa: E731

    def run(f, s, event):
        event.terminal = True
        r = solve_ivp(f, (0, 10), s, method="DOP853", rtol=1e-12, atol=1e-12, events=event)
        return r.y_events[0][0]
    land = lambda t, s: s[1]                                           # noqa: E731
    land.direction = -1
    s = run(ball, [0.0, z[0], z[1], 0.0], land)
    s[3] = -s[3]
    far = lambda t, s: np.sqrt(s[0] ** 2 + 1) - 2                      # noqa: E731
    far.direction = 1
    s = run(ball, s, far)
    top = lambda t, s: s[3]                                            # noqa: E731
    top.direction = -1
    s = run(drag, s, top)
    return np.array([s[1], s[2]])


def test_constant_acceleration_flights_flow_in_closed_form(cache):
    Toss = toss().build()
    model = Toss()
    probe = sybuild.host()
    x0, p = np.array([0.0, 1.0, 2.0, 0.0]), np.array(model.initial_p())
    closed = {ph: probe._probe_flow(model, model.phase_index(ph), 0.2, x0, p) is not None
              for ph in ("fall", "rise", "drag")}
    assert closed == {"fall": True, "rise": False, "drag": False}
    # the closed-form fall: the landing at t = sqrt(2 y0 / g), x = xd t, to root-finding rounding
    P = sm.ReturnMap(model, **ACCURATE)
    ev = P.evaluate([1.0, 2.0])
    assert [e["guard"] for e in ev.events] == ["land", "far", "top"]
    t = np.sqrt(2.0 / 9.81)
    assert ev.events[0]["time"] == pytest.approx(t, rel=1e-13)
    np.testing.assert_allclose(ev.events[0]["x"], [2.0 * t, 0.0, 2.0, -9.81 * t], rtol=1e-13, atol=1e-13)
    # the whole stride against scipy's
    for z in ([1.0, 2.0], [1.4, 2.5], [0.8, 3.0]):
        np.testing.assert_allclose(P(z), _toss_stride_scipy(z), rtol=1e-9, atol=1e-10)
    # and every derivative, the closed-form flow's and its curvature bounds included
    rep = sy.check_derivatives(model, {"fall": [x0, np.array([0.1, 0.7, -1.0, 2.0])], "drag": [x0]},
                               sections={"apex": [[1.0, 2.0]]})
    assert "phase 'fall': flow Jacobian in p" in rep and "guard 'land': |h''| over its curvature bound in 'fall'" in rep
    assert not any("'rise'" in k and "flow" in k for k in rep)
