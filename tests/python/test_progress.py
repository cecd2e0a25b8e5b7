"""progress= on every long call: with True a tqdm bar on stderr whose final count is the
number of units the call made (starts, continuation points, evaluations, grid points,
strides, SOS rounds, scenarios, transition pairs), against its total; with False nothing
on stderr; the default (None) silent when stderr is not a terminal (as under pytest),
shown in a Jupyter kernel, and overridden by STRIDEMAP_PROGRESS; a bad value a TypeError naming ``progress``; no bar
left open when a call ends by an exception or Ctrl-C.

The counts are compared with what the call reports about itself (``GaitSearch.starts``,
``len(Family)``, ``TuneResult.evaluations``, the strides of ``basin.iterate``, the rounds
in ``SosEstimate.history``), so a bar that skipped or double-counted a unit fails.
"""
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import stridemap as sm
import sweep_points
from stridemap import basin
from stridemap._util import progress as progress_module

REQUEST = (1.0, (0.20, 0.2033))   # the README's bounding request (Scout II)


@pytest.fixture(autouse=True)
def no_environment(monkeypatch):
    """The default unaffected by the environment the tests run in."""
    monkeypatch.delenv(progress_module.ENVIRONMENT, raising=False)


def final_count(err, desc):
    """(n, total) of the last state of the bar ``desc`` that tqdm wrote to ``err``."""
    found = re.findall(re.escape(desc) + r": [^\r\n]*?(\d+)/(\d+) \[", err)
    assert found, f"no bar {desc!r} in stderr: {err!r}"
    return tuple(int(v) for v in found[-1])


def open_bars():
    from tqdm.auto import tqdm
    return len(getattr(tqdm, "_instances", ()))


# --- the calls, each returning (desc, units it made, total) ---------------------------------------

def _bounding_gait():
    return sm.find_gait(sm.models.Bounding(), *REQUEST, search=False)


def call_find_gaits(progress):
    s = sm.find_gaits(sm.models.Bounding(), *REQUEST, samples=2, max_attempts=6, progress=progress)
    # the base gait of the continuation, then the 2 x 2 grid of (theta, thetad)
    return "find_gaits", len(s.starts), 1 + 2 * 2


def call_continue_family(progress):
    f = sm.continue_family(_bounding_gait(), "touchdown_posterior", max_points=4, progress=progress)
    return "continue_family (touchdown_posterior)", len(f), 4


def rosenbrock(x):
    return (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2


def call_tune(progress):
    r = sm.tune(rosenbrock, [-1.2, 1.0], [(-2, 2), (-2, 2)], max_evaluations=30, progress=progress)
    return "tune (LN_BOBYQA)", r.evaluations, 30


def call_minimax(progress):
    f1 = lambda x: (x[0] - 1) ** 2 + x[1] ** 2   # noqa: E731
    f2 = lambda x: (x[0] + 1) ** 2 + x[1] ** 2   # noqa: E731
    r = sm.tuning.minimax([f1, f2], [0.7, 0.3], [(-3, 3), (-3, 3)], algorithm="LN_COBYLA", max_evaluations=40,
                          progress=progress)
    assert len(r.history) == r.evaluations
    return "minimax (LN_COBYLA)", r.evaluations, 41   # x0, then at most max_evaluations


def call_sweep_run(progress):
    ds = sm.sweep.run(sweep_points.closed_form, {"x": [0.0, 1.0, 4.0], "y": [0.5, 1.5]}, chunks=2, threads=1,
                      progress=progress)
    return "sweep", int(ds.status.size), 6


def call_sweep_gaits(progress):
    grid = {"forward_speed": [1.0, 1.02], "touchdown_anterior": [0.20], "touchdown_posterior": [0.2033]}
    ds = sm.sweep.gaits(sm.models.Bounding, grid, chunks=1, threads=1, progress=progress)
    assert (ds.status == 0).all()
    return "gaits", int(ds.status.size), 2


def _controller():
    return sm.studies.minitaur.table_controller(2.25)


def call_iterate(progress):
    C = _controller()
    Z0 = C.z_star + 1e-3 * np.random.default_rng(0).standard_normal((10, 6))
    conv, _, strides, _ = basin.iterate(C, Z0, max_strides=50, threads=1, progress=progress)
    assert conv.all()
    return "strides", int(strides.max()), 50   # one batch stride per stride of the slowest sample


def call_sampling_chunked(progress):
    e = basin.sampling_estimate(_controller(), np.eye(6), 1e-6, samples=10, chunks=4, max_strides=20,
                                progress=progress)
    return "basin samples", len(e.converged), 10


def toy_taylor():
    """x+ = x/2 + x^2 (1-D; H = 2): the SOS test model of test_basin.py."""
    return basin.TaylorModel(z_star=np.zeros(1), A=np.array([[0.5]]), H=np.array([[[2.0]]]),
                             step=np.ones(1), step_discrepancy=0.0, asymmetry=0.0, residual=0.0)


def call_sos(progress):
    est = basin.sos_estimate(toy_taylor(), S0=np.eye(1), eps=0.01, iterations=2, progress=progress)
    return "sos_estimate", sum(1 for step in est.history if step[0] == "rho"), 2


def shifted_square(x, s):
    return float((x[0] - s) ** 2)


def call_scenarios(progress):
    rep = sm.tuning.Scenarios(shifted_square, [-1.0, 0.0, 1.0, 2.0], threads=2).evaluate([0.5], progress=progress)
    return "scenarios (training)", len(rep.values), 4


def call_transitions(progress):
    mt = sm.studies.minitaur
    _, results = mt.simulated_transition_matrix([_controller(), mt.table_controller(1.15)], strides_after=3,
                                                progress=progress)
    return "transitions", len(results), 2


CALLS = [call_find_gaits, call_continue_family, call_tune, call_minimax, call_sweep_run, call_sweep_gaits,
         call_iterate, call_sampling_chunked, call_sos, call_scenarios, call_transitions]
IDS = [c.__name__[5:] for c in CALLS]


@pytest.mark.parametrize("call", CALLS, ids=IDS)
def test_the_bar_counts_the_units_the_call_made(call, capsys):
    desc, units, total = call(True)
    n, shown_total = final_count(capsys.readouterr().err, desc)
    assert units >= 1
    assert (n, shown_total) == (units, total)
    assert open_bars() == 0


@pytest.mark.parametrize("call", CALLS, ids=IDS)
def test_false_and_the_default_off_a_terminal_write_nothing(call, capsys):
    call(False)
    assert capsys.readouterr().err == ""
    call(None)   # pytest's captured stderr is no terminal, and no Jupyter kernel runs
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("call", [call_tune, call_sweep_run, call_scenarios], ids=["tune", "sweep_run", "scenarios"])
def test_the_environment_variable_overrides_the_default_only(call, capsys, monkeypatch):
    monkeypatch.setenv(progress_module.ENVIRONMENT, "1")
    desc, units, total = call(None)
    assert final_count(capsys.readouterr().err, desc) == (units, total)
    call(False)   # an explicit False wins over the environment
    assert capsys.readouterr().err == ""
    monkeypatch.setenv(progress_module.ENVIRONMENT, "0")
    call(None)
    assert capsys.readouterr().err == ""
    desc, units, total = call(True)   # and an explicit True
    assert final_count(capsys.readouterr().err, desc) == (units, total)
    monkeypatch.setenv(progress_module.ENVIRONMENT, "yes")
    with pytest.raises(ValueError, match="STRIDEMAP_PROGRESS.*'yes'"):
        call(None)


def test_the_default_follows_the_terminal_and_the_kernel(monkeypatch):
    class Terminal:
        def isatty(self):
            return True
    assert progress_module.enabled(None) is False
    monkeypatch.setattr(sys, "stderr", Terminal())
    assert progress_module.enabled(None) is True


@pytest.mark.parametrize("call", CALLS, ids=IDS)
@pytest.mark.parametrize("bad", ["yes", 1, 0.5, [True]])
def test_a_bad_value_is_a_type_error_naming_progress(call, bad):
    with pytest.raises(TypeError, match=r"^progress: expected True, False or None, got "):
        call(bad)


def test_numpy_bools_are_accepted(capsys):
    desc, units, total = call_tune(np.bool_(True))
    assert final_count(capsys.readouterr().err, desc) == (units, total)


# --- an exception or Ctrl-C mid-call closes the bar -----------------------------------------------

class Stop(Exception):
    pass


def after(k, exc, fn=None):
    """A callable that calls ``fn`` (if any) k times, then raises ``exc``."""
    calls = [0]

    def f(*args, **kwargs):
        calls[0] += 1
        if calls[0] > k:
            raise exc
        return fn(*args, **kwargs) if fn is not None else 0.0
    return f


def interrupt_find_gaits(monkeypatch):
    from stridemap.gaits import search
    monkeypatch.setattr(search, "_deflated_solve", after(2, KeyboardInterrupt, search._deflated_solve))
    call_find_gaits(True)


def interrupt_continue_family(monkeypatch):
    from stridemap.gaits import continuation
    g = _bounding_gait()
    monkeypatch.setattr(continuation._arclength, "correct", after(2, KeyboardInterrupt,
                                                                  continuation._arclength.correct))
    sm.continue_family(g, "touchdown_posterior", max_points=4, progress=True)


def interrupt_tune(monkeypatch):
    sm.tune(after(3, Stop(), rosenbrock), [-1.2, 1.0], [(-2, 2), (-2, 2)], max_evaluations=30, progress=True)


def interrupt_minimax(monkeypatch):
    sm.tuning.minimax([after(3, Stop(), rosenbrock)], [0.7, 0.3], [(-3, 3), (-3, 3)], algorithm="LN_COBYLA",
                      progress=True)


def interrupt_sweep_run(monkeypatch):
    sm.sweep.run(after(2, KeyboardInterrupt, lambda x: {"v": x}), {"x": np.arange(6.0)}, chunks=1, threads=1,
                 progress=True)


def interrupt_iterate(monkeypatch):
    C = _controller()
    F = basin.ClosedLoop(C)
    monkeypatch.setattr(type(F), "batch", after(2, KeyboardInterrupt, type(F).batch))
    basin.iterate(F, C.z_star + 1e-3 * np.ones((3, 6)), max_strides=50, progress=True)


def interrupt_sos(monkeypatch):
    monkeypatch.setattr(basin.sos._SosProgram, "solve", after(3, KeyboardInterrupt, basin.sos._SosProgram.solve))
    call_sos(True)


def interrupt_scenarios(monkeypatch):
    sm.tuning.Scenarios(after(2, Stop(), shifted_square), [0.0, 1.0, 2.0, 3.0]).evaluate([0.5], progress=True)


def interrupt_transitions(monkeypatch):
    from stridemap.studies.minitaur import transitions
    monkeypatch.setattr(transitions, "transition_simulation", after(1, KeyboardInterrupt,
                                                                    transitions.transition_simulation))
    call_transitions(True)


INTERRUPTS = [interrupt_find_gaits, interrupt_continue_family, interrupt_tune, interrupt_minimax,
              interrupt_sweep_run, interrupt_iterate, interrupt_sos, interrupt_scenarios, interrupt_transitions]


@pytest.mark.parametrize("interrupt", INTERRUPTS, ids=[i.__name__[10:] for i in INTERRUPTS])
def test_no_bar_is_left_open_by_an_exception(interrupt, monkeypatch, capsys):
    with pytest.raises((Stop, KeyboardInterrupt)) as caught:   # its traceback keeps the call's frames alive
        interrupt(monkeypatch)
    assert capsys.readouterr().err != ""   # the bar was shown
    assert open_bars() == 0, caught


# --- Dask and the import ------------------------------------------------------------------------

def test_a_sweep_on_dask_counts_the_points_as_the_chunks_complete(capsys):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=None) as client:
        ds = sm.sweep.run(sweep_points.closed_form, {"x": [0.0, 1.0, 4.0, 9.0], "y": [0.5]}, chunks=1,
                          client=client, progress=True)
    err = capsys.readouterr().err
    assert final_count(err, "sweep") == (4, 4) == (int(ds.status.size),) * 2
    assert "chunks 4/4" in err


def test_tqdm_is_imported_only_when_a_bar_is_shown():
    code = ("import sys, stridemap as sm\n"
            "sm.tune(lambda x: (x[0] - 0.3) ** 2, [0.0], [(-1, 1)], max_evaluations=5, progress=False)\n"
            "sm.sweep.run(lambda x: {'v': x}, {'x': [1.0, 2.0]}, progress=None)\n"
            "assert 'tqdm' not in sys.modules, 'tqdm imported without a bar'\n")
    env = {k: v for k, v in os.environ.items() if k != progress_module.ENVIRONMENT}
    subprocess.run([sys.executable, "-c", code], check=True, env=env, stdin=subprocess.DEVNULL,
                   stderr=subprocess.PIPE, timeout=120)


def test_the_default_shows_the_bar_in_a_jupyter_kernel():
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(
        "import stridemap as sm\n"
        "r = sm.tune(lambda x: (x[0] - 0.3) ** 2, [0.0], [(-1, 1)], max_evaluations=5)\n"
        "print(r.evaluations)")]
    # the kernel inherits this environment, STRIDEMAP_PROGRESS removed (no_environment)
    nbclient.NotebookClient(nb, timeout=120, kernel_name="python3").execute()
    outputs = nb.cells[0].outputs
    err = "".join(o.get("text", "") for o in outputs if o.get("name") == "stderr")
    evaluations = int("".join(o.get("text", "") for o in outputs if o.get("name") == "stdout"))
    assert final_count(err, "tune (LN_BOBYQA)") == (evaluations, 5)
