"""The physical parameters of any model."""
from .._core import HybridSystem

__all__ = ["parameters"]


def parameters(model):
    """The model's physical parameters as a dict (SI units)."""
    if not isinstance(model, HybridSystem):
        raise TypeError(f"model: expected a stridemap model, got {type(model).__name__}")
    return dict(zip(model.parameter_names, model.parameter_values))
