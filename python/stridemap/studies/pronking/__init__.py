"""Seed 000 (Cherouvim & Papadopoulos, pronking with pitch control): speed scenarios of the
controlled pronk (:mod:`.scenarios`) and the tuning of its pitch feedback, nominal and
robust (:mod:`~stridemap.studies.pronking.tuning`). The model is :class:`stridemap.models.Pronking`, the controller
:class:`stridemap.policies.PronkPitchControl`; both are re-exported here."""
from ...models.pronking import PASSIVE_CHANGES, PRONKING_DEFAULTS, Pronking
from ...policies.pronking import PronkPitchControl
from . import scenarios, tuning
from .scenarios import ScenarioResult, run_scenario, speed_profile, steady_gait

__all__ = ["Pronking", "PRONKING_DEFAULTS", "PASSIVE_CHANGES", "PronkPitchControl", "scenarios", "tuning",
           "ScenarioResult", "run_scenario", "speed_profile", "steady_gait"]
