"""The progress bar of every long loop (sweeps, sampled basins, tuning, transition
matrices): tqdm's, imported only when a bar is asked for (tqdm is optional)."""
from . import validate as check


def progress(show, iterable=None, **kwargs):
    """``iterable`` itself when ``show`` is false; otherwise a ``tqdm.auto`` bar over it
    (or, without an iterable, a bar to ``update`` by hand; ``kwargs`` go to tqdm)."""
    if not check.flag("progress", show):
        return iterable
    from tqdm.auto import tqdm
    return tqdm(iterable, **kwargs)
