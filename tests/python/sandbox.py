"""A child process that runs stridemap calls under a wall-clock limit.

Robustness tests send hostile inputs through the public API. A call that never
returns, or that takes the interpreter down (a signal in the C++ core), must fail
the test that made it and leave the rest of the session running, so such calls run
here: one spawned worker process executes module-level functions sent to it by
reference, and the parent kills it (by its pid) when it overruns its limit or
restarts it when it has died.

The worker classifies the outcome itself, since only it holds the exception
classes of its own copy of the module:

* ``("returned", value)`` -- the call returned (``value`` is whatever the function
  chose to send back, e.g. a summary of the result);
* ``("raised", name, message)`` -- it raised one of the documented exceptions:
  ``ValueError``, ``TypeError``, a :class:`stridemap.StrideError` subclass or
  :class:`stridemap.ConvergenceError`;
* ``("unexpected", name, traceback)`` -- anything else (including a failed
  assertion inside the function about the returned value).

:meth:`Sandbox.run` adds ``("hang", seconds)`` and ``("crash", exitcode)``.
"""
import multiprocessing
import signal
import sys
import time
import traceback

#: Address-space limit of the worker (bytes): a runaway allocation raises
#: MemoryError there instead of exhausting the machine.
MEMORY_LIMIT = 4 << 30


def _die_with_parent():
    """Linux: SIGKILL the worker when the pytest process dies (prctl PR_SET_PDEATHSIG)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)
    except OSError:
        pass


def _serve(conn):
    _die_with_parent()
    try:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    except (ImportError, ValueError, OSError):
        pass
    import stridemap as sm

    documented = (ValueError, TypeError, sm.StrideError, sm.ConvergenceError)
    conn.send("ready")
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        fn, args, kwargs = msg
        t0 = time.perf_counter()
        try:
            out = ("returned", fn(*args, **kwargs))
        except documented as err:
            out = ("raised", type(err).__name__, str(err))
        except BaseException as err:  # noqa: B902 - reported to the parent, which fails the test
            out = ("unexpected", type(err).__name__, traceback.format_exc())
        conn.send(out + (time.perf_counter() - t0,))


class Sandbox:
    """One worker process; :meth:`run` calls ``fn(*args, **kwargs)`` in it."""

    def __init__(self):
        self._ctx = multiprocessing.get_context("spawn")
        self._proc = None
        self._conn = None

    def _start(self):
        self._conn, child = self._ctx.Pipe()
        self._proc = self._ctx.Process(target=_serve, args=(child,), daemon=True,
                                       name="stridemap-sandbox")
        self._proc.start()
        child.close()
        # Start-up (spawn, imports) is not charged to the first call's limit.
        if not self._conn.poll(120) or self._conn.recv() != "ready":
            raise RuntimeError("the sandbox worker did not start")

    def _stop(self, kill):
        if self._proc is None:
            return
        if kill:
            self._proc.kill()
        else:
            try:
                self._conn.send(None)
            except OSError:
                pass
        self._proc.join(timeout=10)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join()
        self._conn.close()
        self._proc = self._conn = None

    def close(self):
        self._stop(kill=False)

    def run(self, fn, *args, timeout=10.0, **kwargs):
        """Outcome tuple of ``fn(*args, **kwargs)`` (see the module docstring);
        the last element is the wall time in seconds."""
        if self._proc is None or not self._proc.is_alive():
            self._stop(kill=True)
            self._start()
        t0 = time.perf_counter()
        self._conn.send((fn, args, kwargs))
        if not self._conn.poll(timeout):
            self._stop(kill=True)
            return ("hang", time.perf_counter() - t0)
        try:
            return self._conn.recv()
        except (EOFError, OSError):
            self._proc.join(timeout=10)
            code = self._proc.exitcode
            self._stop(kill=True)
            name = signal.Signals(-code).name if code is not None and code < 0 else code
            return ("crash", name, time.perf_counter() - t0)


def describe(outcome):
    kind = outcome[0]
    if kind == "hang":
        return f"did not return within {outcome[1]:.1f} s (hang)"
    if kind == "crash":
        return f"killed the worker process ({outcome[1]})"
    if kind == "unexpected":
        return f"raised an undocumented {outcome[1]}:\n{outcome[2]}"
    if kind == "raised":
        return f"raised {outcome[1]}: {outcome[2]}"
    return f"returned {outcome[1]!r}"

