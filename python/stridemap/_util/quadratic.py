"""The quadratic form of the basin estimates and transition matrices."""
import numpy as np

__all__ = ["quadratic_form"]


def quadratic_form(x, S):
    """``x' S x`` for each row of ``x`` (any leading dimensions). einsum sums each row in
    the same order whatever the number of rows, so a batch is bitwise the rows alone."""
    return np.einsum("...i,ij,...j->...", x, S, x)
