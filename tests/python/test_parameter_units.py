"""Every built-in model declares the SI unit of each physical parameter with the parameter
(C++ ``set_parameters(names, values, units)``, ``parameter_units()`` in Python), and a gait
sweep labels a swept parameter with it. The expected units are those of each model's
header (the seeds' tables: Scout II, Table I of seed 003; the pronk of seed 000; the
Minitaur of seed 002)."""
import numpy as np
import pytest

import stridemap as sm

EXPECTED = {
    "SLIP": dict(mass="kg", stiffness="N/m", leg_length="m", gravity="m/s^2"),
    "Bounding": dict(mass="kg", inertia="kg m^2", hip_to_com="m", leg_length="m", stiffness="N/m",
                     gravity="m/s^2"),
    "Pronking": dict(body_mass="kg", body_inertia="kg m^2", half_hip_spacing="m", leg_length="m",
                     stiffness="N/m", damping="N s/m", leg_mass="kg", leg_inertia="kg m^2", leg_com="m",
                     gravity="m/s^2", positioning_time="s"),
    "Minitaur": dict(mass="kg", inertia="kg m^2", hip_spacing="m", gravity="m/s^2", start_x="m"),
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_parameter_has_its_unit_in_the_order_of_the_names(name):
    m = getattr(sm.models, name)()
    units = m.parameter_units()
    assert list(units) == list(m.parameter_names)
    assert units == EXPECTED[name]


def test_the_units_are_dimensionally_consistent():
    # m g / k is a length and k / m a squared frequency: the units' exponents of kg, m, s
    # (N = kg m s^-2) add up as the model's equations need.
    base = {"kg": (1, 0, 0), "m": (0, 1, 0), "s": (0, 0, 1), "N": (1, 1, -2)}

    def dims(unit):
        total = np.zeros(3, int)
        for i, part in enumerate(unit.split("/")):
            for factor in part.split():
                sym, _, power = factor.partition("^")
                total += (1 if i == 0 else -1) * int(power or 1) * np.array(base[sym])
        return total

    for name in EXPECTED:
        u = getattr(sm.models, name)().parameter_units()
        mass = u.get("mass", u.get("body_mass"))
        np.testing.assert_array_equal(dims(mass) + dims(u["gravity"]), dims("N"))
        if "stiffness" in u:
            np.testing.assert_array_equal(dims(mass) + dims(u["gravity"]) - dims(u["stiffness"]), dims("m"))


def test_a_gait_sweep_labels_a_swept_parameter_with_the_models_unit():
    ds = sm.sweep.gaits(sm.models.Bounding, {"stiffness": [7040.0], "forward_speed": [1.2],
                                             "touchdown_anterior": [0.20], "touchdown_posterior": [0.26]},
                        progress=False, threads=1)
    assert ds.stiffness.attrs["units"] == "N/m"
    assert ds.forward_speed.attrs["units"] == "m/s"
