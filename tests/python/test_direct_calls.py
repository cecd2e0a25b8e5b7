"""ReturnMap.__call__ and ReturnMap.jacobian, bound directly in C++: the same results as
ReturnMap.evaluate, a new array per call, and every other argument through the checked
path with its errors (the Ctrl-C of both calls is tested in test_interrupt.py)."""
import numpy as np
import pytest

import stridemap as sm

Z = np.array([0.322965936451375, -0.023206545975564, 1.2, -0.048585848929677, -4.685648620654215])


@pytest.fixture(scope="module")
def P():
    return sm.ReturnMap(sm.models.Bounding(), sm.policies.FixedTouchdown(anterior=0.20, posterior=0.26))


def test_call_is_the_evaluated_stride_in_a_new_array(P):
    ref = P.evaluate(Z)
    a = P(Z)
    # The same computation (one C++ map, one state): bit for bit.
    np.testing.assert_array_equal(a, ref.z)
    assert type(a) is np.ndarray and a.dtype == np.float64 and a.shape == (5,) and a.flags.owndata
    a[:] = 0.0
    b = P(Z)
    np.testing.assert_array_equal(b, ref.z)
    assert b is not a


def test_jacobian_is_the_evaluated_jacobian(P):
    ref = P.evaluate(Z, derivatives="state")
    z1, J = P.jacobian(Z)
    np.testing.assert_array_equal(z1, ref.z)
    np.testing.assert_array_equal(J, ref.jacobian)
    assert J.shape == (5, 5) and J.flags.c_contiguous
    J[:] = 0.0
    np.testing.assert_array_equal(P.jacobian(Z)[1], ref.jacobian)


def test_any_array_layout_and_type_gives_the_same_stride(P):
    ref = P(Z)
    strided = np.zeros((5, 3))
    strided[:, 1] = Z
    reversed_view = Z[::-1].copy()[::-1]           # a negative stride
    ref_jacobian = P.jacobian(Z)
    for z in (strided[:, 1], reversed_view, list(Z), tuple(Z), Z.astype(np.longdouble)):
        np.testing.assert_array_equal(P(z), ref)
        for a, b in zip(P.jacobian(z), ref_jacobian):
            np.testing.assert_array_equal(a, b)

    class Sub(np.ndarray):
        pass

    np.testing.assert_array_equal(P(Z.view(Sub)), ref)


def test_alpha_goes_through_the_checked_path(P):
    alpha = P.alpha.copy()
    alpha[P.alpha_names.index("touchdown_posterior")] = 0.25
    np.testing.assert_array_equal(P(Z, alpha), P.evaluate(Z, alpha).z)
    np.testing.assert_array_equal(P(Z, alpha=alpha), P.evaluate(Z, alpha).z)
    np.testing.assert_array_equal(P.jacobian(Z, alpha)[1], P.evaluate(Z, alpha, derivatives="state").jacobian)


@pytest.mark.parametrize("call", ["__call__", "jacobian"])
def test_bad_arguments_raise_named_errors(P, call):
    f = getattr(P, call)
    with pytest.raises(ValueError, match="z"):
        f(Z[:4])
    with pytest.raises(ValueError, match="z"):
        f(np.zeros((5, 1)))
    with pytest.raises(ValueError, match="z"):
        f(np.array([np.nan, *Z[1:]]))           # the fast path's own check
    with pytest.raises((TypeError, ValueError), match="z"):
        f("not a state")
    with pytest.raises(ValueError, match="alpha"):
        f(Z, np.zeros(3))
    with pytest.raises(TypeError):
        f()


def test_a_failed_stride_raises_its_typed_error(P):
    high = np.array([1.0, 0.0, 1.0, 0.0, 0.0])      # the anterior hip above the leg length
    for f in (P, P.jacobian):
        with pytest.raises(sm.StrideError, match="not an anterior touchdown state"):
            f(high)
