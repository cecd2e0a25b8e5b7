"""The ``Examples`` sections of the numpydoc docstrings run as written (doctest): an example
on an API page that no longer works fails here."""
import doctest
import importlib
import warnings

import pytest

#: The modules whose docstrings carry runnable examples.
MODULES = [
    "stridemap.maps.return_map",
    "stridemap.gaits.search",
    "stridemap.gaits.continuation",
    "stridemap.gaits.gait",
    "stridemap.control.tuning.optimizer",
    "stridemap.sweep.run",
    "stridemap.models.bounding",
    "stridemap.maps.stability",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        result = doctest.testmod(importlib.import_module(name), optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, f"{name}: no examples"
    assert result.failed == 0
