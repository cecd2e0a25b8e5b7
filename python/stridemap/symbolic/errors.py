"""The exceptions of symbolic models, each naming the piece it is about."""

__all__ = ["ModelError", "CompilerNotFoundError", "CompileError", "DerivativeError"]


class ModelError(ValueError):
    """A declaration that cannot make a model (an unknown symbol, a guard no phase
    watches, a reset of the wrong size, a section that cannot be lifted, ...); the
    message starts with the piece: ``guard 'collision': ...``."""


class CompilerNotFoundError(RuntimeError):
    """No C++ compiler to build a symbolic model with."""


class CompileError(RuntimeError):
    """The generated C++ did not compile (or compiling is disabled): ``first_error`` is
    the compiler's first error line, ``source`` the generated file, ``log`` its output."""

    def __init__(self, message, *, source=None, first_error=None, log=""):
        super().__init__(message)
        self.source = source
        self.first_error = first_error
        self.log = log


class DerivativeError(AssertionError):
    """A Jacobian that differs from its central finite difference
    (:func:`stridemap.symbolic.check_derivatives`): ``piece`` names it, ``error`` is
    the largest difference and ``tolerance`` the bound it exceeds."""

    def __init__(self, message, *, piece=None, error=None, tolerance=None):
        super().__init__(message)
        self.piece = piece
        self.error = error
        self.tolerance = tolerance
