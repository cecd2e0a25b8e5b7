"""The generic FixedTouchdown finds a model's touchdown slots from the model (its internal
names ``touchdown_*``), not from its type: one angle per slot, matched by name."""
import numpy as np
import pytest

import stridemap as sm


@pytest.mark.parametrize("model, kwargs, names, values", [
    (sm.models.SLIP(), dict(angle=0.3), ["touchdown_angle"], [0.3]),
    (sm.models.Bounding(), dict(anterior=0.2, posterior=0.26), ["touchdown_anterior", "touchdown_posterior"],
     [0.2, 0.26]),
    # the Minitaur lists posterior before anterior: the values follow the names, not the keywords' order
    (sm.models.Minitaur(), dict(anterior=1.6, posterior=1.8), ["touchdown_posterior", "touchdown_anterior"],
     [1.8, 1.6]),
    (sm.models.Pronking(), dict(front=0.15, back=0.1), ["touchdown_back", "touchdown_front"], [0.1, 0.15]),
], ids=["slip", "bounding", "minitaur", "pronking"])
def test_slots_come_from_the_model(model, kwargs, names, values):
    pol = sm.policies.FixedTouchdown(**kwargs)
    assert pol.slots(model) == (names, values)
    assert names == [n for n in model.internal_names if n.startswith("touchdown_")]


class _Explicit:
    """A policy that names its slots itself (what a model needed before the generic one)."""

    def __init__(self, names, values):
        self.names, self.values = names, values

    def build(self, model):
        return sm._core.FixedControls(model, self.names, self.values)


@pytest.mark.parametrize("model, kwargs, names, values, z", [
    (sm.models.SLIP(), dict(angle=0.3), ["touchdown_angle"], [0.3], [1.0, 2.9907541507601008]),
    (sm.models.Bounding(), dict(anterior=0.2, posterior=0.26002687687946846),
     ["touchdown_anterior", "touchdown_posterior"], [0.2, 0.26002687687946846],
     [0.3229089450775241, -0.023, 1.2, -0.04815599393093451, -4.685398080863915]),
], ids=["slip", "bounding"])
def test_the_generic_policy_is_the_core_policy_of_those_slots(model, kwargs, names, values, z):
    # the same C++ FixedControls on the same slots: the stride is bitwise the same
    x1, A1 = sm.ReturnMap(model, sm.policies.FixedTouchdown(**kwargs)).jacobian(z)
    x2, A2 = sm.ReturnMap(model, _Explicit(names, values)).jacobian(z)
    np.testing.assert_array_equal(x1, x2)
    np.testing.assert_array_equal(A1, A2)


@pytest.mark.parametrize("model, kwargs, words", [
    (sm.models.Bounding(), dict(angle=0.3), "anterior= and posterior="),
    (sm.models.SLIP(), dict(anterior=0.2, posterior=0.2), "angle="),
    (sm.models.Bounding(), dict(anterior=0.2), "got anterior="),
], ids=["angle-on-bounding", "legs-on-slip", "missing-leg"])
def test_a_mismatch_names_the_slots(model, kwargs, words):
    with pytest.raises(ValueError, match=words):
        sm.ReturnMap(model, sm.policies.FixedTouchdown(**kwargs))
