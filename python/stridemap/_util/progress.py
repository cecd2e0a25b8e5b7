"""The progress bar of every long call (gait searches, continuation, tuning, sweeps,
sampled basins, SOS rounds, scenario runs, transition matrices): tqdm's (``tqdm.auto``:
a text bar in a terminal, a widget in a notebook), imported only when a bar is shown.

Every such call takes ``progress=``:

- ``None`` (the default): a bar is shown when stderr is a terminal or a Jupyter kernel
  is running, and not otherwise, so that CI logs, pytest runs and redirected output stay
  clean. The environment variable ``STRIDEMAP_PROGRESS`` overrides this default:
  ``1`` shows the bars, ``0`` silences them (an empty value counts as unset);
- ``True`` shows the bar, ``False`` silences it, whatever the environment.

Any other value is a ``TypeError`` naming ``progress``. A bar counts the call's own
units (evaluations, grid points, continuation steps, starts, strides, scenarios) against
their total where it is known, and is closed when the call ends, by an exception or
Ctrl-C too: :func:`progress` returns a context manager. The calls and their units:
docs/progress.md.
"""
import os
import sys

from . import validate as check

__all__ = ["ENVIRONMENT", "check_progress", "enabled", "progress"]

#: The environment variable that overrides the default (``progress=None``).
ENVIRONMENT = "STRIDEMAP_PROGRESS"


def check_progress(value):
    """``value`` checked: None, True or False (a bool or numpy bool); ``TypeError``
    naming ``progress`` otherwise (a string, a number, a list)."""
    if value is None:
        return None
    try:
        return check.flag("progress", value)
    except TypeError:
        raise TypeError(f"progress: expected True, False or None, got {check.show(value)} "
                        f"({type(value).__name__})") from None


def _interactive():
    """stderr is a terminal, or a Jupyter kernel runs this process."""
    try:
        if sys.stderr is not None and sys.stderr.isatty():
            return True
    except (AttributeError, ValueError):   # a stream without isatty, or closed
        pass
    ipython = sys.modules.get("IPython")
    if ipython is None:
        return False
    try:
        shell = ipython.get_ipython()
    except AttributeError:  # pragma: no cover - a module named IPython that is not IPython
        return False
    return shell is not None and getattr(shell, "kernel", None) is not None


def enabled(value):
    """Whether ``progress=value`` shows a bar (see the module docstring)."""
    value = check_progress(value)
    if value is not None:
        return value
    env = os.environ.get(ENVIRONMENT, "").strip()
    if env == "1":
        return True
    if env == "0":
        return False
    if env:
        raise ValueError(f"{ENVIRONMENT}: expected 0 (no progress bars) or 1 (progress bars), got {env!r}")
    return _interactive()


class _Silent:
    """The bar when none is shown: tqdm's calls, doing nothing (and counting)."""

    def __init__(self, iterable=None, total=None, **_):
        self.iterable, self.total, self.n = iterable, total, 0

    def __iter__(self):
        for x in self.iterable:
            yield x
            self.n += 1

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def update(self, n=1):
        self.n += n

    def set_postfix(self, *args, **kwargs):
        pass

    def set_postfix_str(self, *args, **kwargs):
        pass

    def set_description(self, *args, **kwargs):
        pass

    def close(self):
        pass


def progress(show, iterable=None, **kwargs):
    """A bar over ``iterable`` (or, without one, a bar to ``update`` by hand): a
    ``tqdm.auto`` bar when ``enabled(show)``, else a silent stand-in with the same calls.
    Use it as a context manager (``with progress(p, total=n, desc=...) as bar:``) so the
    bar is closed on every exit; ``kwargs`` go to tqdm (``total``, ``desc``, ``unit``)."""
    if not enabled(show):
        return _Silent(iterable, **kwargs)
    from tqdm.auto import tqdm
    kwargs.setdefault("dynamic_ncols", True)
    return tqdm(iterable, **kwargs)
