"""StrideLqr: a DLQR on any return map (seed 002's (3.23)-(3.26), generalised)."""
import numpy as np
import pytest
import scipy.linalg

import stridemap as sm
from stridemap.studies.pronking import scenarios as ps
from stridemap.studies.minitaur import VppDlqr
from stridemap.control.stride_lqr import StrideLqr


@pytest.fixture(scope="module")
def pronk():
    m = sm.models.Pronking()
    z, _, P = ps.steady_gait(m, sm.policies.PronkPitchControl(0.8, 0.29), [0.29, 0, 0.8, 0, 0.15, 0.2])
    return P, z


def test_gain_solves_the_riccati_equation_of_scipy(pronk):
    # Independent: scipy's DARE solver on the same (A, B, Q, R); K = (R + B'SB)^-1 B'SA.
    P, z = pronk
    L = StrideLqr(P, z, inputs=["forward_speed", "apex_height"], Q=np.diag([1, 10, 1, 10, 1, 1]), R=np.eye(2))
    S = scipy.linalg.solve_discrete_are(L.A, L.B, L.Q, L.R)
    K = np.linalg.solve(L.R + L.B.T @ S @ L.B, L.B.T @ S @ L.A)
    assert np.max(np.abs(L.S - S)) < 1e-9 * np.max(np.abs(S))
    assert np.max(np.abs(L.K - K)) < 1e-9 * max(1.0, np.max(np.abs(K)))
    np.testing.assert_allclose(np.sort(np.abs(L.closed_loop_eigenvalues)),
                               np.sort(np.abs(np.linalg.eigvals(L.A - L.B @ L.K))), atol=1e-10)
    # B holds the named columns of the exact parameter Jacobian
    _, _, B_all = P.parameter_jacobian(z)
    np.testing.assert_array_equal(L.B, B_all[:, [P.alpha_names.index("forward_speed"),
                                                  P.alpha_names.index("apex_height")]])


def test_closed_loop_converges_at_the_linearised_rate(pronk):
    # From a 1e-3 perturbation the distance to z* must shrink, late in the run, by the
    # spectral radius of A - B K per stride (linear theory; measured 0.877 against 0.877,
    # within 5 % over strides 12-20 where the quadratic terms are ~1e-5 relative).
    P, z = pronk
    L = StrideLqr(P, z, inputs=["forward_speed", "apex_height"])
    z0 = z + 1e-3 * np.random.default_rng(0).standard_normal(6)
    Z = L.run(z0, 20)
    d = np.max(np.abs(Z - z), axis=1)
    assert d[-1] < 0.05 * d[0]
    assert (d[20] / d[12]) ** (1 / 8) == pytest.approx(L.spectral_radius, rel=0.05)
    # alpha at z* is the operating point, and the law is affine in z
    np.testing.assert_array_equal(L.alpha(0, z), np.array(P.alpha))
    dz = 1e-4 * np.ones(6)
    da = L.alpha(0, z + dz) - L.alpha(0, z)
    np.testing.assert_allclose(da[L.columns], -L.K @ dz, rtol=1e-9, atol=1e-15)


def test_a_conservative_gait_is_not_stabilisable_by_its_touchdown_angles():
    # The passive bounding gait conserves energy: its eigenvalue 1 cannot be moved by the
    # touchdown angles, so (A, B) is not stabilisable and the DARE has no stabilising
    # solution.
    m = sm.models.Bounding()
    g = sm.find_gait(m, forward_speed=1.2, touchdown=(0.165, 0.26))
    P = sm.ReturnMap(m, sm.policies.FixedTouchdown(anterior=0.165, posterior=0.26))
    names = [n for n in P.alpha_names if "touchdown" in n or n.startswith("gamma")]
    assert len(names) == 2, P.alpha_names
    with pytest.raises(sm.ConvergenceError):
        StrideLqr(P, g.z, inputs=names)


def test_vpp_dlqr_is_the_stride_lqr_with_the_thesis_weights():
    from stridemap import basin
    C = sm.studies.minitaur.table_controller(2.25)
    assert isinstance(C, StrideLqr) and isinstance(C, VppDlqr)
    G = StrideLqr(C.P, C.z_star, inputs=C.inputs, Q=C.Q, R=C.R)
    np.testing.assert_array_equal(G.K, C.K)
    assert G.spectral_radius == C.spectral_radius


def test_bad_inputs_are_named(pronk):
    P, z = pronk
    with pytest.raises(ValueError, match="inputs"):
        StrideLqr(P, z, inputs=["nosuch"])
    with pytest.raises(ValueError, match="ambiguous"):
        StrideLqr(P, z, inputs=["body_mass"])       # the plant's and the controller's copy
    with pytest.raises(ValueError, match="inputs"):
        StrideLqr(P, z, inputs=["apex_height", "apex_height"])
    with pytest.raises(ValueError, match="inputs"):
        StrideLqr(P, z)                              # the pronk's policy does not list its parameters
    with pytest.raises(TypeError, match="inputs"):
        StrideLqr(P, z, inputs="apex_height")
    with pytest.raises(TypeError, match="ReturnMap"):
        StrideLqr("P", z, inputs=["apex_height"])
    with pytest.raises(ValueError, match="Q"):
        StrideLqr(P, z, inputs=["apex_height"], Q=np.eye(3))
