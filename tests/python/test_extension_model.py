"""The public extension point (docs/adding_a_model.md): a model that lives only in
tests/models/hopper, built as its own CMake project against the installed headers and
core library (``find_package(stridemap CONFIG)``), bound as its own pybind11 module,
given traits here, and run through find_gait, find_gaits and continue_family without
any edit to a generic module.

The first run configures and builds it (about 20 s on two cores) into
build/test-hopper; later runs reuse the build. Tolerances: rtol = atol = 1e-12, where
the conservative map's fixed point is attainable to ~1e-12, so 1e-9 is a wide margin;
the independent stride below (scipy DOP853 at 1e-12) agrees to ~1e-9.
"""
import importlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import stridemap as sm
from stridemap.maps.drawing import Drawing
from stridemap.maps.traits import ModelTraits, Seed, register

ROOT = Path(__file__).resolve().parents[2]
SOURCE = ROOT / "tests" / "models" / "hopper"
# STRIDEMAP_HOPPER_BUILD: another build folder (tests/packaging builds it against a wheel).
BUILD = Path(os.environ.get("STRIDEMAP_HOPPER_BUILD", ROOT / "build" / "test-hopper"))
ACCURATE = dict(rtol=1e-12, atol=1e-12)

# Runs against an installed wheel too (tests/packaging/test_wheel.py).
pytestmark = pytest.mark.wheel_safe


def _build():
    if shutil.which("cmake") is None:
        pytest.skip("cmake is not installed")
    import pybind11
    subprocess.run(["cmake", "-S", str(SOURCE), "-B", str(BUILD), f"-Dstridemap_DIR={sm.cmake_dir()}",
                    f"-Dpybind11_DIR={pybind11.get_cmake_dir()}", f"-DPython_EXECUTABLE={sys.executable}"],
                   check=True, capture_output=True)
    subprocess.run(["cmake", "--build", str(BUILD), "-j", str(min(2, os.cpu_count() or 1))],
                   check=True, capture_output=True)


@pytest.fixture(scope="module")
def hopper():
    _build()
    sys.path.insert(0, str(BUILD))
    try:
        mod = importlib.import_module("_hopper")
    finally:
        sys.path.remove(str(BUILD))
    # The traits: everything the generic layer needs, stated once.
    register(mod.Hopper, ModelTraits(
        default_section="apex", forward_speed="xd", gait_parameters=("touchdown_angle",),
        policy=lambda td: sm.policies.FixedTouchdown(angle=td[0]),   # its one slot: touchdown_angle
        # a fixed point of this library at rtol = atol = 1e-12 (max |P(z) - z| = 3e-12)
        seeds=(Seed(2.0, (0.25,), (0.5960831737209443, 2.0), (10.0, 4000.0, 4e5, 0.5, 9.81)),),
        trivial_eigenvalues=(1.0,), free_coordinates={"y": (0.45, 0.8)}, drawing=_hopper_drawing))
    return mod


def _hopper_drawing(model):
    """The mass and its leg (hopper.hpp): in stance the toe is at its memory slot toe_x on
    the ground; in flight mass->toe = l0 (sin gamma, -cos gamma)."""
    l0, gamma, toe = 3, model.internal_index("touchdown_angle"), model.internal_index("toe_x")
    return Drawing(points={"mass": lambda x, p: x[:2],
                           "toe": {"stance": lambda x, p: np.array([p[toe], 0.0]),
                                   "*": lambda x, p: x[:2] + p[l0] * np.array([np.sin(p[gamma]), -np.cos(p[gamma])])}},
                   segments=(("mass", "toe"),), masses={"mass": 0.04}, toes=("toe",))


def scipy_stride(z, gamma, m=10.0, k=4000.0, k3=4e5, l0=0.5, g=9.81):
    """The hopper's apex-to-apex stride, integrated independently (scipy DOP853)."""
    y, xd = z
    t_td = np.sqrt(2 * (y - l0 * np.cos(gamma)) / g)
    x0 = np.array([xd * t_td, l0 * np.cos(gamma), xd, -g * t_td])
    toe = x0[0] + l0 * np.sin(gamma)

    def rhs(t, s):
        dx, dy = s[0] - toe, s[1]
        l = np.hypot(dx, dy)
        c = l0 - l
        a = (k * c + k3 * c ** 3) / (m * l)
        return [s[2], s[3], a * dx, a * dy - g]

    def liftoff(t, s):
        return l0 - np.hypot(s[0] - toe, s[1])
    liftoff.terminal, liftoff.direction = True, -1
    sol = solve_ivp(rhs, (0, 2.0), x0, method="DOP853", rtol=1e-12, atol=1e-12, events=liftoff,
                    first_step=1e-6)
    s = sol.y_events[0][0]
    return np.array([s[1] + s[3] ** 2 / (2 * g), s[2]])


def test_the_model_is_a_stridemap_model(hopper):
    h = hopper.Hopper()
    assert isinstance(h, sm.models.HybridSystem) and h.name == "Hopper"
    assert h.traits.default_section == "apex"
    P = sm.ReturnMap(h, sm.policies.FixedTouchdown(angle=0.25))  # the default section comes from the traits
    assert P.section_name == "apex" and P.coordinates == ["y", "xd"]
    with pytest.raises(ValueError, match="^mass"):
        hopper.Hopper(mass=-1.0)
    with pytest.raises(sm.InvalidStateError):
        P([-0.1, 2.0])


def test_find_gait_and_the_scipy_stride(hopper):
    h = hopper.Hopper()
    g = sm.find_gait(h, 2.3, 0.27, tol=1e-10, **ACCURATE)   # from the seed at (2.0, 0.25)
    assert float(np.max(np.abs(g.return_map(g.z) - g.z))) <= 1e-9
    assert g.forward_speed == pytest.approx(2.3, abs=1e-12) and g.touchdown == (0.27,)
    assert g.phases == ["flight", "stance", "flight"]
    np.testing.assert_allclose(scipy_stride(g.z, 0.27), g.z, rtol=0, atol=1e-8)
    # one trivial eigenvalue (energy)
    assert np.min(np.abs(g.eigenvalues - 1)) < 1e-6 and len(g.nontrivial_eigenvalues) == 1


def test_continue_family_and_find_gaits(hopper):
    h = hopper.Hopper()
    g = sm.find_gait(h, 2.0, 0.25, tol=1e-10, **ACCURATE)
    f = sm.continue_family(g, "touchdown_angle", max_points=5, step=0.005)
    assert len(f) == 5 and np.all(f.residual <= 1e-9)
    np.testing.assert_allclose(f.speed, 2.0, atol=1e-10)
    f = sm.continue_family(g, "hardening", max_points=4, step=0.02)
    assert len(f) == 4 and np.all(f.residual <= 1e-9)
    r = sm.find_gaits(h, 2.0, 0.25, samples=5)
    assert len(r) >= 1 and all(np.max(np.abs(x.return_map(x.z) - x.z)) <= 1e-9 for x in r)


def test_animate_draws_the_hopper_from_its_traits(hopper, tmp_path):
    from PIL import Image
    h = hopper.Hopper()
    traj = sm.ReturnMap(h, sm.policies.FixedTouchdown(angle=0.25)).simulate(h.traits.seeds[0].z, dense_dt=5e-3)
    anim = sm.plotting.animate(traj, h, fps=10.0)
    # frames at t0 + k / fps, k = 0 .. floor(T fps) (sm.plotting.animation)
    n = int(np.floor((traj.t[-1] - traj.t[0]) * 10.0 * (1 + 1e-9))) + 1
    toe = [ln for ln in anim.ax.lines if ln.get_gid() == "toe:toe"][0].get_xydata()[0]
    # hopper.hpp: the stride starts at the apex, in flight: toe = mass + l0 (sin gamma, -cos gamma)
    np.testing.assert_allclose(toe, traj.x[0, :2] + 0.5 * np.array([np.sin(0.25), -np.cos(0.25)]), atol=1e-12)
    with Image.open(sm.plotting.save_animation(anim, tmp_path / "hopper.gif", dpi=40)) as im:
        assert im.n_frames == n
