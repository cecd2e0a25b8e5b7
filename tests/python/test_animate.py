"""sm.plotting.animate and sm.plotting.strobe on every built-in model (docs/animation.md).

Each model's stick figure comes from its traits (``ModelTraits(drawing=...)``); the tests
read the drawn artists' data (never pixels) and compare the toes with the model's
kinematics written out here from the conventions of its C++ header
(cpp/include/stridemap/models/*.hpp), not with the drawing's own point functions. The
walking study (seed 001) has no hybrid model and no Trajectory, so it has no animation;
the out-of-tree hopper is animated in test_extension_model.py (it needs its build).

Tolerance: the drawing evaluates the same closed forms in double precision (the
Minitaur's toe through the five-bar linkage's inverse and forward kinematics), so the
toes agree to rounding; 1e-9 m is that with a wide margin.
"""
import math
import re
import shutil
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from PIL import Image

import stridemap as sm
from stridemap.maps.traits import ModelTraits, register

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# An animation that a test reads without rendering it warns when it is collected.
pytestmark = [pytest.mark.filterwarnings("ignore:Animation was deleted without rendering"),
              pytest.mark.filterwarnings("ignore::stridemap.MultipleGaitsWarning")]

TOL = 1e-9   # m (module docstring)
FPS, SPEED = 10.0, 1.0


def _e(a):
    return np.array([math.cos(a), math.sin(a)])


def slip():
    m = sm.models.SLIP()
    P = sm.ReturnMap(m, sm.policies.FixedTouchdown(angle=0.3))
    tr = P.simulate(m.traits.seeds[0].z, strides=1, dense_dt=5e-3)

    def toes(x):   # slip.hpp: apex, in flight: mass->toe = l0 (sin gamma, -cos gamma)
        return {"toe": x[:2] + 1.0 * np.array([math.sin(0.3), -math.cos(0.3)])}
    return m, tr, toes


def bounding():
    m = sm.models.Bounding()
    s = m.traits.seeds[3]
    ga, gp = s.gait_parameters
    P = sm.ReturnMap(m, sm.policies.FixedTouchdown(anterior=ga, posterior=gp))
    tr = P.simulate(s.z, strides=2, dense_dt=5e-3)

    def toes(x):   # bounding.hpp: hips C +- L e(theta); hip->toe = l0 (sin gamma, -cos gamma)
        L, l0 = 0.276, 0.323
        ha, hp = x[:2] + L * _e(x[2]), x[:2] - L * _e(x[2])
        return {"toe_anterior": ha + l0 * np.array([math.sin(ga), -math.cos(ga)]),
                "toe_posterior": hp + l0 * np.array([math.sin(gp), -math.cos(gp)])}
    return m, tr, toes


def pronking():
    m = sm.models.Pronking()
    z = np.array([0.29, 0.0, 0.8, 0.0, 0.15, 0.12])
    tr = sm.ReturnMap(m, sm.policies.PronkPitchControl(0.8, 0.29)).simulate(z, strides=2, dense_dt=5e-3)

    def toes(x):   # pronking.hpp: apex, legs at rest at their commanded angles z[4], z[5]
        d, L = 0.25, 0.25
        hb, hf = x[:2] - d * _e(x[2]), x[:2] + d * _e(x[2])
        return {"toe_back": hb + L * np.array([math.sin(z[4]), -math.cos(z[4])]),
                "toe_front": hf + L * np.array([math.sin(z[5]), -math.cos(z[5])])}
    return m, tr, toes


def minitaur(terrain=None):
    m = sm.models.Minitaur() if terrain is None else sm.models.Minitaur.step_down(0.041, at=0.2)
    s = m.traits.seeds[0]
    tr = sm.ReturnMap(m, m.traits.policy(s.gait_parameters)).simulate(s.z, strides=1, dense_dt=5e-3)

    def toes(x):   # minitaur.hpp: hips C +- (L/2) e(theta); in the air T = H - l e(theta_td), l = 0.2
        L, (tp, ta) = 0.4344, s.gait_parameters
        ha, hp = x[:2] + 0.5 * L * _e(x[2]), x[:2] - 0.5 * L * _e(x[2])
        return {"toe_posterior": hp - 0.2 * _e(tp), "toe_anterior": ha - 0.2 * _e(ta)}
    return m, tr, toes


CASES = {"slip": slip, "bounding": bounding, "pronking": pronking, "minitaur": minitaur,
         "minitaur_step_down": lambda: minitaur("step")}
#: Frames per second of each case's GIF: 7-9 frames over its trajectory.
CASE_FPS = {"slip": 20.0, "bounding": 10.0, "pronking": 14.0, "minitaur": 50.0, "minitaur_step_down": 50.0}


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    return request.param, *CASES[request.param]()


def _toes(ax):
    return {ln.get_gid()[4:]: ln.get_xydata() for ln in ax.lines if (ln.get_gid() or "").startswith("toe:")}


def test_the_gif_has_the_frames_of_the_sampling_and_frame_0_the_models_toes(case, tmp_path):
    name, model, traj, toes = case
    fps = CASE_FPS[name]
    anim = sm.plotting.animate(traj, model, fps=fps, speed=SPEED)
    # the rule of sm.plotting.animation: frames at t0 + k speed / fps, k = 0 .. floor(T fps / speed)
    expected = math.floor((traj.t[-1] - traj.t[0]) * fps / SPEED * (1 + 1e-9)) + 1
    assert len(anim.frame_times) == expected and expected >= 7
    drawn = _toes(anim.ax)
    want = toes(traj.x[0])
    assert set(drawn) == set(want)
    for toe, xy in want.items():
        assert drawn[toe].shape == (1, 2)
        np.testing.assert_allclose(drawn[toe][0], xy, atol=TOL, rtol=0, err_msg=f"{name}: {toe}")
    label = [t for t in anim.ax.texts if t.get_gid() == "label"][0].get_text()
    assert label == f"{traj.phase_names[traj.phase[0]]}   t = {traj.t[0]:.3f} s"
    path = sm.plotting.save_animation(anim, tmp_path / f"{name}.gif", dpi=40)
    with Image.open(path) as im:
        assert im.n_frames == expected
    plt.close(anim.ax.figure)


def test_stance_toes_stay_on_the_ground_within_leg_reach_across_strides(case):
    """Every frame of every stride: a toe drawn in stance is on the ground and no farther
    from its hip than the leg's rest length (a stance leg is compressed); the second
    stride's toe slots are in that stride's own frame, which the drawing shifts."""
    name, model, traj, _ = case
    reach = {"slip": 1.0, "bounding": 0.323, "pronking": 0.25}.get(name, 0.2)   # the Minitaur's l = 0.2
    ground = sm.maps.drawing_of(model).ground
    anim = sm.plotting.animate(traj, model, fps=40.0, speed=SPEED)
    ax = anim.ax
    legs = [ln.get_xydata() for ln in ax.lines if (ln.get_gid() or "").startswith("segment:")]
    checked = 0
    for k, i in enumerate(anim.frame_samples):
        anim.draw_frame(k)
        phase = traj.phase_names[traj.phase[i]].split("_")
        for toe, xy in _toes(ax).items():
            leg = toe.split("_")[-1]
            if phase[0] == "double" or (phase[0] == "stance" and (leg in phase or leg == "toe")):
                assert abs(xy[0, 1] - ground.height(xy[0, 0])) < TOL, f"{name}: {toe} off the ground at frame {k}"
                # the hip: the first vertex of the polyline that ends at this toe
                hip = [ln.get_xydata()[0] for ln in ax.lines if (ln.get_gid() or "").endswith("-" + toe)][0]
                assert np.hypot(*(xy[0] - hip)) <= reach + TOL
                checked += 1
    assert legs and checked > 0
    plt.close(ax.figure)


def test_the_pronks_leg_masses_sit_on_the_legs():
    model, traj, toes = pronking()
    anim = sm.plotting.animate(traj, model, fps=FPS)
    ax = anim.ax
    masses = {p.get_gid(): p for p in ax.patches if (p.get_gid() or "").startswith("mass:leg_mass")}
    assert set(masses) == {"mass:leg_mass_back", "mass:leg_mass_front"}
    x = traj.x[0]
    for leg, s in (("back", -1.0), ("front", 1.0)):
        hip = x[:2] + s * 0.25 * _e(x[2])
        toe = toes(x)[f"toe_{leg}"]
        # pronking.hpp: the leg's CoM on the leg axis at l1 = 0.125 m from the hip
        np.testing.assert_allclose(masses[f"mass:leg_mass_{leg}"].center, hip + 0.125 * (toe - hip) / 0.25, atol=TOL)
    massless = sm.models.Pronking.passive()
    assert not any((p.get_gid() or "").startswith("mass:leg")
                   for p in sm.plotting.strobe(traj, massless, count=2).axes[0].patches)
    plt.close("all")


def test_the_minitaur_draws_its_step():
    model, traj, _ = minitaur("step")
    fig = sm.plotting.strobe(traj, model, count=3)
    ground = [ln for ln in fig.axes[0].lines if ln.get_gid() == "ground"][0].get_xydata()
    # terrain.hpp: h = 0 before x = 0.2, -0.041 from there on: a vertical drop at 0.2
    drop = np.flatnonzero(np.isclose(ground[:, 0], 0.2))
    assert len(drop) == 2 and list(ground[drop, 1]) == [0.0, -0.041]
    plt.close(fig)


@pytest.mark.parametrize("kwargs, poses", [(dict(count=5), 5), (dict(count=1), 1), (dict(dt=0.1), None)])
def test_the_strobe_figure_has_its_poses(kwargs, poses):
    model, traj, _ = bounding()
    if poses is None:   # poses at t0 + k dt, k = 0 .. floor(T / dt)
        poses = math.floor((traj.t[-1] - traj.t[0]) / 0.1) + 1
    fig = sm.plotting.strobe(traj, model, **kwargs)
    ax = fig.axes[0]
    toes = [ln for ln in ax.lines if (ln.get_gid() or "").startswith("toe:")]
    assert len(toes) == 2 * poses
    assert sum(p.get_gid() == "body" for p in ax.patches) == poses
    assert [ln.get_gid() for ln in ax.lines].count("path") == 1
    plt.close(fig)


def test_inline_html_and_explicit_frame_times():
    model, traj, _ = slip()
    anim = sm.plotting.animate(traj, model, times=[traj.t[0], 0.5 * traj.t[-1]], window=2.0)
    assert len(anim.frame_samples) == 2 and anim.frame_samples[0] == 0
    assert traj.t[anim.frame_samples[1] - 1] < 0.5 * traj.t[-1] <= traj.t[anim.frame_samples[1]]
    html = anim._repr_html_()
    assert "<script" in html and html.count("data:image/png;base64") == 2
    plt.close(anim.ax.figure)


class Undrawn(sm.models.SLIP):
    """A model class whose traits have no drawing."""


register(Undrawn, ModelTraits(default_section="apex", forward_speed="xd", gait_parameters=("touchdown_angle",),
                              policy=lambda td: sm.policies.FixedTouchdown(angle=td[0])))


def test_bad_input_is_named():
    model, traj, _ = slip()
    empty = sm.Trajectory(t=np.zeros(0), x=np.zeros((0, 4)), phase=np.zeros(0, dtype=int),
                          phase_names=traj.phase_names, state_names=traj.state_names)
    with pytest.raises(ValueError, match="traj: the trajectory has no samples"):
        sm.plotting.animate(empty, model)
    with pytest.raises(ValueError, match="traj: the trajectory has no samples"):
        sm.plotting.strobe(empty, model)
    with pytest.raises(TypeError, match="traj: expected a stridemap Trajectory"):
        sm.plotting.animate(traj.x, model)
    with pytest.raises(TypeError, match="model: SLIP .*Undrawn.* has no drawing"):
        sm.plotting.animate(traj, Undrawn())
    for fps in (0.0, -5.0):
        with pytest.raises(ValueError, match="fps"):
            sm.plotting.animate(traj, model, fps=fps)
    with pytest.raises(ValueError, match="speed"):
        sm.plotting.animate(traj, model, speed=0.0)
    with pytest.raises(ValueError, match="times: .*leave the trajectory"):
        sm.plotting.animate(traj, model, times=[0.0, traj.t[-1] + 1.0])
    with pytest.raises(ValueError, match="fps: .*exceed MAX_FRAMES"):
        sm.plotting.animate(traj, model, fps=1e5)
    with pytest.raises(ValueError, match="model: the trajectory's states"):
        sm.plotting.animate(traj, sm.models.Bounding())
    with pytest.raises(ValueError, match="count"):
        sm.plotting.strobe(traj, model, count=0)
    anim = sm.plotting.animate(traj, model, fps=2.0)
    with pytest.raises(ValueError, match="path: expected a .gif or .mp4"):
        sm.plotting.save_animation(anim, "out.avi")
    plt.close("all")


def test_mp4_without_ffmpeg_is_a_clear_error(monkeypatch, tmp_path):
    model, traj, _ = slip()
    anim = sm.plotting.animate(traj, model, fps=2.0)
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(RuntimeError, match="needs ffmpeg, which is not on the PATH"):
        sm.plotting.save_animation(anim, tmp_path / "gait.mp4")
    assert not (tmp_path / "gait.mp4").exists()
    plt.close("all")


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg is not installed")
def test_mp4_with_ffmpeg(tmp_path):
    model, traj, _ = slip()
    path = sm.plotting.save_animation(sm.plotting.animate(traj, model, fps=4.0), tmp_path / "gait.mp4", dpi=40)
    assert path.stat().st_size > 0
    plt.close("all")


def test_the_docs_snippet_runs(tmp_path, monkeypatch, capsys):
    """docs/animation.md's snippet writes its GIF (with the frames of the rule) and PNG."""
    text = (Path(__file__).resolve().parents[2] / "docs" / "animation.md").read_text()
    block = re.findall(r"```python\n(.*?)```", text, re.S)[0]
    monkeypatch.chdir(tmp_path)
    ns = {}
    exec(compile(block, "docs/animation.md", "exec"), ns)
    traj = ns["traj"]
    frames = math.floor((traj.t[-1] - traj.t[0]) * 12 / 0.5 * (1 + 1e-9)) + 1
    assert capsys.readouterr().out.strip() == f"{frames} frames"
    with Image.open(tmp_path / "bounding.gif") as im:
        assert im.n_frames == frames
    assert (tmp_path / "bounding_strobe.png").read_bytes()[:4] == b"\x89PNG"
    plt.close("all")


def test_ground_and_drawing_descriptions():
    from stridemap.maps.drawing import Drawing, Ground
    g = Ground(heights=(0, -0.041), edges=(0.2,), slope=0.1)   # integers are heights in m too
    # h(x) = heights[i] + slope x: 0 + 0.01 before the edge, -0.041 + 0.03 after
    np.testing.assert_allclose(g.height([0.1, 0.3]), [0.01, -0.011], rtol=0, atol=1e-15)
    xs, ys = g.profile(0, 1)
    np.testing.assert_allclose(xs, [0.0, 0.2, 0.2, 1.0])
    np.testing.assert_allclose(ys, [0.0, 0.02, -0.021, 0.059], rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="heights: expected one more height than edges"):
        Ground(heights=(0.0, 1.0))
    with pytest.raises(ValueError, match="edges: expected strictly increasing"):
        Ground(heights=(0.0, 0.0, 0.0), edges=(1.0, 0.0))
    f = lambda x, p: x[:2]   # noqa: E731
    with pytest.raises(ValueError, match="segments: unknown point 'b'"):
        Drawing(points={"a": f}, segments=(("a", "b"),))
    with pytest.raises(TypeError, match=r"points\['a'\]: expected a callable"):
        Drawing(points={"a": 3.0})
    with pytest.raises(ValueError, match="masses: expected positive radii"):
        Drawing(points={"a": f}, masses={"a": -1.0})
    d = Drawing(points={"a": {"stance": f}})
    with pytest.raises(ValueError, match="no formula for the phase 'flight'"):
        d.point("a", np.zeros(4), np.zeros(1), "flight")
    with pytest.raises(TypeError, match="drawing: expected a stridemap.maps.drawing.Drawing"):
        ModelTraits(default_section="apex", forward_speed="xd", gait_parameters=(), policy=lambda td: None,
                    drawing="stick")
