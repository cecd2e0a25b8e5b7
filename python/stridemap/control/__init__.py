"""Stride control: discrete LQR on a return map's parameters (:mod:`stridemap.control.stride_lqr`) and
controller tuning over NLopt with nominal and robust objectives (:mod:`stridemap.control.tuning`)."""
from .stride_lqr import StrideLqr
from . import tuning
from .tuning import TuneResult, tune

__all__ = ["StrideLqr", "tuning", "TuneResult", "tune"]
