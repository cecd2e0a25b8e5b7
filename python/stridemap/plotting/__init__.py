"""Plotting helpers for stridemap results (matplotlib).

matplotlib is imported inside the functions, so ``import stridemap.plotting`` costs
nothing until a figure is drawn.

==============================  =============================================================
:func:`plot_trajectory`         the states of a Trajectory over time, lines at its events
:func:`plot_eigenvalues`        eigenvalues in the complex plane with the unit circle
:func:`plot_family`             a continuation Family: spectral radius, folds, stability
:func:`animate`                 the model as a stick figure moving through a Trajectory
                                (a FuncAnimation; inline in Jupyter)
:func:`save_animation`          an animation to a GIF (Pillow) or an MP4 (ffmpeg)
:func:`strobe`                  poses at equal time steps along the path (a Figure)
:func:`frame_times`             the frame times of :func:`animate`
==============================  =============================================================

The stick figures come from the models' traits (:mod:`stridemap.maps.drawing`). The
root locus of seed 003 is :func:`stridemap.studies.bounding.plot_root_locus`.
"""
from .._util.deprecation import moved
from . import traces, drawing, animation
from .traces import (EVENT_STYLES, FAMILY_QUANTITIES, one_axes, plot_eigenvalues, plot_family, plot_trajectory,
                     state_label)
from .animation import MAX_FRAMES, animate, frame_times, save_animation, strobe

__all__ = ["plot_trajectory", "plot_eigenvalues", "plot_family", "state_label", "one_axes", "EVENT_STYLES",
           "FAMILY_QUANTITIES", "animate", "save_animation", "strobe", "frame_times", "MAX_FRAMES",
           "traces", "drawing", "animation"]

#: seed 003's root locus plot moved to its study.
__getattr__ = moved("stridemap.plotting", {"plot_root_locus": "stridemap.studies.bounding:plot_root_locus"})
