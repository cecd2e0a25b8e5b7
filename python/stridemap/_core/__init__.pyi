"""
stridemap C++ core: hybrid integration, return maps and exact Jacobians
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
from . import constrained
__all__: list[str] = ['Bounding', 'BoundingController', 'BoundingGaitReference', 'ConstraintViolationError', 'ConvergenceError', 'DlqrResult', 'EventRecord', 'FailureCheck', 'FallError', 'FiveBarLeg', 'FixedControls', 'FixedPointOptions', 'FixedPointResult', 'HybridSystem', 'IntegratorError', 'IntegratorKind', 'InvalidStateError', 'MinimizeResult', 'Minitaur', 'NoLiftoffError', 'NoTouchdownError', 'PronkControlGains', 'PronkPitchControl', 'Pronking', 'PronkingParameters', 'ReturnMap', 'SLIP', 'STATUS_NAMES', 'Section', 'SectionNotReachedError', 'SimulationOptions', 'SimulationResult', 'StabilityReport', 'StrideEquation', 'StrideError', 'StrideEvaluation', 'StridePolicy', 'Terrain', 'VirtualPivot', 'analyze_stability', 'constrained', 'dlqr', 'fix_coordinate', 'fix_parameter', 'minimize', 'minimize_algorithm_uses_gradient', 'minimize_algorithms', 'nlopt_code_message', 'saltation_matrix', 'simulate', 'solve_fixed_point', 'solve_fixed_point_bounded']
class StrideError(RuntimeError):
    """
    A stride could not be completed. Attributes: status, phase, time, state.
    """
class FallError(StrideError):
    """
    A hip or the torso reached the ground.
    """
class NoTouchdownError(StrideError):
    """
    A flight phase exceeded its maximum duration.
    """
class NoLiftoffError(StrideError):
    """
    A stance phase exceeded its maximum duration.
    """
class IntegratorError(StrideError):
    """
    SUNDIALS or the event search failed.
    """
class InvalidStateError(StrideError):
    """
    The state lies outside the section's domain.
    """
class SectionNotReachedError(StrideError):
    """
    Too many events before the section was reached.
    """
class ConstraintViolationError(StrideError):
    """
    A model constraint was violated.
    """
class ConvergenceError(RuntimeError):
    """
    A numerical search (Newton, NLopt, Riccati) did not converge.
    """
class IntegratorKind:
    """
    Members:
    
      cvodes
    
      arkode
    
      dop853
    """
    __members__: typing.ClassVar[dict[str, IntegratorKind]]
    arkode: typing.ClassVar[IntegratorKind]
    cvodes: typing.ClassVar[IntegratorKind]
    dop853: typing.ClassVar[IntegratorKind]
    @typing.overload
    def __eq__(self, other: IntegratorKind) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: IntegratorKind) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class FailureCheck:
    """
    How a ReturnMap confirms a failed stride.
    
    Members:
    
      none
    
      tighter
    
      other_backend
    """
    __members__: typing.ClassVar[dict[str, FailureCheck]]
    none: typing.ClassVar[FailureCheck]
    other_backend: typing.ClassVar[FailureCheck]
    tighter: typing.ClassVar[FailureCheck]
    @typing.overload
    def __eq__(self, other: FailureCheck) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: FailureCheck) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class SimulationOptions:
    """
    Options of a hybrid simulation.
    """
    confirm_failures: FailureCheck
    integrator: IntegratorKind
    sensitivity_error_control: bool
    def __init__(self) -> None:
        ...
    def validate(self) -> None:
        ...
    @property
    def atol(self) -> float:
        ...
    @atol.setter
    def atol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def dense_dt(self) -> float:
        ...
    @dense_dt.setter
    def dense_dt(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def guard_tol(self) -> float:
        ...
    @guard_tol.setter
    def guard_tol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_events(self) -> int:
        ...
    @max_events.setter
    def max_events(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_phase_time(self) -> float:
        ...
    @max_phase_time.setter
    def max_phase_time(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_samples(self) -> int:
        ...
    @max_samples.setter
    def max_samples(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_step(self) -> float:
        ...
    @max_step.setter
    def max_step(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_steps(self) -> int:
        ...
    @max_steps.setter
    def max_steps(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def rtol(self) -> float:
        ...
    @rtol.setter
    def rtol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class Section:
    """
    A Poincare section.
    """
    @property
    def coordinates(self) -> list[str]:
        ...
    @property
    def dim(self) -> int:
        ...
    @property
    def name(self) -> str:
        ...
class HybridSystem:
    """
    Base class of all models.
    """
    def energy(self, phase: typing.SupportsInt | typing.SupportsIndex, x: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], p: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> float:
        """
        Total mechanical energy, J.
        """
    def guard_index(self, name: str) -> int:
        ...
    def guard_value(self, guard: typing.SupportsInt | typing.SupportsIndex, x: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], p: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> float:
        ...
    def initial_p(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    def internal_index(self, name: str) -> int:
        ...
    def parameter_units(self) -> dict:
        """
        The SI unit of each physical parameter, {name: unit} in the order of parameter_names ('' where the model gives none).
        """
    def phase_index(self, name: str) -> int:
        ...
    def section(self, name: str | None = None) -> Section:
        """
        The section the model declares under this name (default: the first declared).
        """
    def section_names(self) -> list[str]:
        """
        The names of the sections the model declares.
        """
    def vector_field(self, phase: typing.SupportsInt | typing.SupportsIndex, x: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], p: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    @property
    def guard_names(self) -> list[str]:
        ...
    @property
    def internal_names(self) -> list[str]:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def parameter_names(self) -> list[str]:
        ...
    @property
    def parameter_values(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    @property
    def phase_names(self) -> list[str]:
        ...
    @property
    def state_names(self) -> list[str]:
        ...
    @property
    def traits(self):
        """
        The model's :class:`~stridemap.maps.traits.ModelTraits` (``TypeError`` if it has none).
        """
class EventRecord:
    """
    One event of a simulation.
    """
    @property
    def S(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        ...
    @property
    def dt(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    @property
    def from_phase(self) -> int:
        ...
    @property
    def guard(self) -> int:
        ...
    @property
    def p(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    @property
    def t(self) -> float:
        ...
    @property
    def to_phase(self) -> int:
        ...
    @property
    def x(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
class SimulationResult:
    @property
    def S(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        ...
    @property
    def dt(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    @property
    def events(self) -> list[EventRecord]:
        ...
    @property
    def phase(self) -> int:
        ...
    @property
    def phases(self) -> list[int]:
        ...
    @property
    def q(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    @property
    def reached_section(self) -> bool:
        ...
    @property
    def t(self) -> float:
        ...
    @property
    def x(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
class SLIP(HybridSystem):
    """
    Spring-loaded inverted pendulum: state (x, y, xd, yd), touchdown angle from the vertical (toe ahead positive). Section 'apex': z = (y, xd).
    """
    @staticmethod
    def __setstate__(*args, **kwargs):
        """
        setstate(self: object, state: object) -> None
        """
    def __getstate__(self) -> tuple[tuple]:
        ...
    def __init__(self, mass: typing.SupportsFloat | typing.SupportsIndex = 80.0, stiffness: typing.SupportsFloat | typing.SupportsIndex = 20000.0, leg_length: typing.SupportsFloat | typing.SupportsIndex = 1.0, gravity: typing.SupportsFloat | typing.SupportsIndex = 9.81) -> None:
        ...
class Bounding(HybridSystem):
    """
    Sagittal bounding model with massless springy legs (seed 003, Table I). State (x, y, theta, xd, yd, thetad); theta > 0 nose up; leg angles from the vertical, toe ahead positive. Sections 'anterior_touchdown' (z = y, theta, xd, yd, thetad) and 'apex' (z = y, theta, xd, thetad).
    """
    @staticmethod
    def __setstate__(*args, **kwargs):
        """
        setstate(self: object, state: object) -> None
        """
    @staticmethod
    def leg_angle(leg: str, x: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], p: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> float:
        """
        Angle of a stance leg from the vertical (toe ahead positive), rad.
        """
    def __getstate__(self) -> tuple[tuple]:
        ...
    def __init__(self, mass: typing.SupportsFloat | typing.SupportsIndex = 20.865, inertia: typing.SupportsFloat | typing.SupportsIndex = 1.39, hip_to_com: typing.SupportsFloat | typing.SupportsIndex = 0.276, leg_length: typing.SupportsFloat | typing.SupportsIndex = 0.323, stiffness: typing.SupportsFloat | typing.SupportsIndex = 7040.0, gravity: typing.SupportsFloat | typing.SupportsIndex = 9.81) -> None:
        ...
class StridePolicy:
    """
    Base class of stride policies.
    """
    @property
    def name(self) -> str:
        ...
    @property
    def parameter_names(self) -> list[str]:
        ...
    @property
    def parameter_values(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
class FixedControls(StridePolicy):
    """
    Internal control slots held at constant values.
    """
    def __init__(self, system: HybridSystem, slots: collections.abc.Sequence[str], values: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> None:
        ...
class BoundingGaitReference:
    """
    Nominal values of a bounding gait for the controllers of seed 003.
    """
    def __init__(self) -> None:
        ...
    @property
    def dphi_a(self) -> float:
        ...
    @dphi_a.setter
    def dphi_a(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def dphi_p(self) -> float:
        ...
    @dphi_p.setter
    def dphi_p(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def energy(self) -> float:
        ...
    @energy.setter
    def energy(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def forward_speed(self) -> float:
        ...
    @forward_speed.setter
    def forward_speed(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gamma_a_td(self) -> float:
        ...
    @gamma_a_td.setter
    def gamma_a_td(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gamma_p_lo(self) -> float:
        ...
    @gamma_p_lo.setter
    def gamma_p_lo(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gamma_p_td(self) -> float:
        ...
    @gamma_p_td.setter
    def gamma_p_td(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class BoundingController(StridePolicy):
    """
    Seed 003 controller: (32)-(33) with gain c, energy controller (35) with gain K, velocity feedback (36) with gain K_vel.
    """
    def __init__(self, model: Bounding, gait: BoundingGaitReference, c: typing.SupportsFloat | typing.SupportsIndex, K: typing.SupportsFloat | typing.SupportsIndex = 0.0, K_vel: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> None:
        ...
class FiveBarLeg:
    """
    Minitaur's five-bar leg (seed 002, Appendix A re-derived): motor angles (q1, q2) <-> virtual leg (length l_v, angle phi = theta_v - q3).
    """
    @staticmethod
    def __setstate__(*args, **kwargs):
        """
        setstate(self: object, state: object) -> None
        """
    def __getstate__(self) -> tuple[tuple[float, float, float]]:
        ...
    def __init__(self, upper: typing.SupportsFloat | typing.SupportsIndex = 0.1, lower: typing.SupportsFloat | typing.SupportsIndex = 0.2, foot: typing.SupportsFloat | typing.SupportsIndex = 0.025) -> None:
        ...
    def forward(self, q1: typing.SupportsFloat | typing.SupportsIndex, q2: typing.SupportsFloat | typing.SupportsIndex) -> tuple[float, float]:
        """
        (l_v, phi) of the motor angles (2.1); theta_v = q3 + phi.
        """
    def inverse(self, length: typing.SupportsFloat | typing.SupportsIndex, angle: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        """
        Motor angles (q1, q2) of the virtual leg (length, phi).
        """
    def jacobian(self, q1: typing.SupportsFloat | typing.SupportsIndex, q2: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 3]"]:
        """
        d(l_v, theta_v)/d(q1, q2, q3), 2x3 (the leg's block of J(q), (2.1)).
        """
    def motor_torques(self, q1: typing.SupportsFloat | typing.SupportsIndex, q2: typing.SupportsFloat | typing.SupportsIndex, axial_force: typing.SupportsFloat | typing.SupportsIndex, leg_torque: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        """
        tau = J^T F (2.2) for F = (axial force N, torque about theta_v N m).
        """
    @property
    def foot(self) -> float:
        ...
    @property
    def lower(self) -> float:
        ...
    @property
    def max_length(self) -> float:
        ...
    @property
    def min_length(self) -> float:
        ...
    @property
    def upper(self) -> float:
        ...
class Terrain:
    """
    Piecewise-flat ground height h(x).
    """
    @staticmethod
    def __setstate__(*args, **kwargs):
        """
        setstate(self: object, state: object) -> None
        """
    @staticmethod
    def flat() -> Terrain:
        ...
    @staticmethod
    def step(at: typing.SupportsFloat | typing.SupportsIndex, depth: typing.SupportsFloat | typing.SupportsIndex) -> Terrain:
        """
        A step down of depth (m) at x = at (m).
        """
    def __getstate__(self) -> tuple[list[float], list[float]]:
        ...
    @typing.overload
    def __init__(self) -> None:
        ...
    @typing.overload
    def __init__(self, edges: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], heights: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> None:
        ...
    def height(self, x: typing.SupportsFloat | typing.SupportsIndex) -> float:
        ...
    @property
    def edges(self) -> list[float]:
        ...
    @property
    def heights(self) -> list[float]:
        ...
class Minitaur(HybridSystem):
    """
    Sagittal Minitaur bounding with massless virtual spring legs on five-bar linkages (seed 002). State (x, y, theta, xd, yd, thetad); leg angles of the toe-to-hip vector from +x (pi/2 vertical). Section 'posterior_liftoff': z = (q1p, q2p, q3, dq1p, dq2p, dq3).
    """
    @staticmethod
    def __setstate__(*args, **kwargs):
        """
        setstate(self: object, state: object) -> None
        """
    @staticmethod
    def leg_angle(leg: str, x: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], p: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> float:
        """
        Angle of the toe-to-hip vector of a leg whose toe is at p's toe slots, rad.
        """
    def __getstate__(self) -> tuple[tuple, FiveBarLeg, Terrain]:
        ...
    def __init__(self, mass: typing.SupportsFloat | typing.SupportsIndex = 2.3, inertia: typing.SupportsFloat | typing.SupportsIndex = 0.027232, hip_spacing: typing.SupportsFloat | typing.SupportsIndex = 0.4344, gravity: typing.SupportsFloat | typing.SupportsIndex = 9.8, start_x: typing.SupportsFloat | typing.SupportsIndex = 0.0, leg: FiveBarLeg = ..., terrain: Terrain = ...) -> None:
        ...
    def leg_load(self, leg: str, x: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], p: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], thrust: bool = False) -> dict:
        """
        Motor angles/speeds/torques (tau = J^T F, (2.2)) and the ground reaction force of a stance leg at (x, p).
        """
    def section_state(self, x: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], toe: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], hip_spacing: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        Thesis coordinates z of the torso state x with the posterior toe at toe.
        """
    def torso_state(self, z: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], toe: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], hip_spacing: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        Torso state (x, y, theta, xd, yd, thetad) of z with the posterior toe at toe.
        """
    @property
    def leg(self) -> FiveBarLeg:
        ...
    @property
    def terrain(self) -> Terrain:
        ...
class VirtualPivot(StridePolicy):
    """
    Virtual pivot point policy (seed 002, (3.11)-(3.13), (4.7)-(4.8)); theta = k_p, k_a, d_p, d_a, l_p, theta_td_p [, l_a, theta_td_a when not symmetric] [, p_p, p_a with thrust].
    """
    def __init__(self, model: Minitaur, values: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], symmetric: bool = True, thrust: bool = False) -> None:
        ...
    @property
    def symmetric(self) -> bool:
        ...
    @property
    def thrust(self) -> bool:
        ...
class PronkingParameters:
    """
    Physical parameters of the pronking model (seed 000, SI units).
    """
    def __init__(self) -> None:
        ...
    @property
    def body_inertia(self) -> float:
        ...
    @body_inertia.setter
    def body_inertia(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def body_mass(self) -> float:
        ...
    @body_mass.setter
    def body_mass(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def damping(self) -> float:
        ...
    @damping.setter
    def damping(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gravity(self) -> float:
        ...
    @gravity.setter
    def gravity(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def half_hip_spacing(self) -> float:
        ...
    @half_hip_spacing.setter
    def half_hip_spacing(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def leg_com(self) -> float:
        ...
    @leg_com.setter
    def leg_com(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def leg_inertia(self) -> float:
        ...
    @leg_inertia.setter
    def leg_inertia(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def leg_length(self) -> float:
        ...
    @leg_length.setter
    def leg_length(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def leg_mass(self) -> float:
        ...
    @leg_mass.setter
    def leg_mass(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def positioning_time(self) -> float:
        ...
    @positioning_time.setter
    def positioning_time(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def stiffness(self) -> float:
        ...
    @stiffness.setter
    def stiffness(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class Pronking(HybridSystem):
    """
    Planar pronking model with leg mass and damping (seed 000). State (x, y, theta, xd, yd, thetad, clock_back, clock_front); theta > 0 nose up; leg angles from the vertical, toe ahead positive. Section 'apex': z = (y, theta, xd, thetad, gamma_b_td, gamma_f_td).
    """
    @staticmethod
    def __setstate__(*args, **kwargs):
        """
        setstate(self: object, state: object) -> None
        """
    @staticmethod
    def air_leg_angle(leg: str, x: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], p: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> tuple[float, float]:
        """
        (gamma, gammad) of a leg on its prescribed air trajectory.
        """
    @staticmethod
    def angular_momentum(x: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], p: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> float:
        """
        Angular momentum of body and legs about the system CoM (seed eq. 4), kg m^2/s.
        """
    @staticmethod
    def angular_momentum_coefficients(theta: typing.SupportsFloat | typing.SupportsIndex, gamma_b: typing.SupportsFloat | typing.SupportsIndex, gamma_f: typing.SupportsFloat | typing.SupportsIndex, p: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> tuple[float, float, float]:
        """
        (D1, D2, D3) of eq. (4).
        """
    @staticmethod
    def design_inertia(stiffness: typing.SupportsFloat | typing.SupportsIndex, mass: typing.SupportsFloat | typing.SupportsIndex, damping: typing.SupportsFloat | typing.SupportsIndex, half_hip_spacing: typing.SupportsFloat | typing.SupportsIndex) -> float:
        """
        Body inertia of the design rule (seed eqs 25-28), kg m^2.
        """
    @staticmethod
    def stance_leg_angle(leg: str, x: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], p: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> tuple[float, float]:
        """
        (gamma, gammad) of a leg whose toe is at its toe slot.
        """
    def __getstate__(self) -> tuple[tuple, bool]:
        ...
    def __init__(self, parameters: PronkingParameters, seed_mass_form: bool = True) -> None:
        ...
    @property
    def seed_mass_form(self) -> bool:
        ...
class PronkControlGains:
    """
    Gains and set points of the pronking controller.
    """
    def __init__(self) -> None:
        ...
    @property
    def apex_height(self) -> float:
        ...
    @apex_height.setter
    def apex_height(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def energy_gain(self) -> float:
        ...
    @energy_gain.setter
    def energy_gain(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def forward_speed(self) -> float:
        ...
    @forward_speed.setter
    def forward_speed(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_gamma_dif(self) -> float:
        ...
    @max_gamma_dif.setter
    def max_gamma_dif(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pitch_gain(self) -> float:
        ...
    @pitch_gain.setter
    def pitch_gain(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pitch_rate_gain(self) -> float:
        ...
    @pitch_rate_gain.setter
    def pitch_rate_gain(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def seed_law_gain(self) -> float:
        ...
    @seed_law_gain.setter
    def seed_law_gain(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def speed_gain(self) -> float:
        ...
    @speed_gain.setter
    def speed_gain(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PronkPitchControl(StridePolicy):
    """
    Seed 000 pitch control by gamma_dif (15)-(21) with a speed and height law for gamma_sum and the stance torque.
    """
    @staticmethod
    def pitch_coefficients(theta_td: typing.SupportsFloat | typing.SupportsIndex, thetad_td: typing.SupportsFloat | typing.SupportsIndex, tau_sum: typing.SupportsFloat | typing.SupportsIndex, forward_speed: typing.SupportsFloat | typing.SupportsIndex, gamma_sum: typing.SupportsFloat | typing.SupportsIndex, stance_time: typing.SupportsFloat | typing.SupportsIndex, body_inertia: typing.SupportsFloat | typing.SupportsIndex, half_hip_spacing: typing.SupportsFloat | typing.SupportsIndex, stiffness: typing.SupportsFloat | typing.SupportsIndex, damping: typing.SupportsFloat | typing.SupportsIndex, leg_length: typing.SupportsFloat | typing.SupportsIndex) -> tuple[float, float]:
        """
        (a0, a1) of eq. (17) from the linear pitch dynamics (14).
        """
    def __init__(self, plant: Pronking, controller_model: PronkingParameters, gains: PronkControlGains, pitch_control: bool = True) -> None:
        ...
    def touchdown_command(self, x: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], p: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> tuple[float, float]:
        """
        (gamma_b_td, gamma_f_td) commanded at a liftoff into flight.
        """
    @property
    def pitch_control(self) -> bool:
        ...
class MinimizeResult:
    """
    Result of minimize (NLopt).
    """
    @property
    def code(self) -> int:
        ...
    @property
    def constraint_evaluations(self) -> int:
        ...
    @property
    def evaluations(self) -> int:
        ...
    @property
    def fun(self) -> float:
        ...
    @property
    def history_f(self) -> list[float]:
        ...
    @property
    def history_x(self) -> list[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]]:
        ...
    @property
    def max_constraint(self) -> float:
        ...
    @property
    def message(self) -> str:
        ...
    @property
    def x(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
class StrideEvaluation:
    """
    One evaluation of a return map.
    """
    @property
    def failure_refuted(self) -> bool:
        ...
    @property
    def jacobian(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        ...
    @property
    def parameter_jacobian(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        ...
    @property
    def period(self) -> float:
        ...
    @property
    def period_gradient(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    @property
    def simulation(self) -> SimulationResult:
        ...
    @property
    def z(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
class ReturnMap:
    """
    Poincare return map P(z, alpha).
    """
    def __init__(self, system: HybridSystem, policy: StridePolicy, section: Section, options: SimulationOptions = ...) -> None:
        ...
    def alpha_index(self, name: str) -> int:
        ...
    def batch(self, z: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, n]"], alphas: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, n]"] | None = None, jacobian: bool = False, threads: typing.SupportsInt | typing.SupportsIndex = 0) -> dict:
        """
        Parallel evaluation of many rows; failures give a status code per sample.
        """
    def evaluate(self, z: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], alpha: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"] | None = None, derivatives: str = 'none') -> StrideEvaluation:
        """
        Evaluates one stride; derivatives in {'none', 'state', 'all'}.
        """
    def image(self, z: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], alpha: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"] | None = None) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        P(z, alpha) alone (the fast path of __call__).
        """
    def image_and_jacobian(self, z: typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], alpha: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"] | None = None) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]]:
        """
        (P(z, alpha), dP/dz) (the fast path of jacobian).
        """
    def lift(self, z: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], int]:
        """
        Lift Sigma(z): (x0, p0, start phase) of a stride from z.
        """
    def trajectory(self, z: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], alpha: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"] | None = None, dense_dt: typing.SupportsFloat | typing.SupportsIndex = 0.001, max_samples: typing.SupportsInt | typing.SupportsIndex | None = None) -> tuple[StrideEvaluation, tuple]:
        """
        One stride with a dense record: (evaluation, (t, x, phase)); samples every dense_dt s
        (0: the integrator's steps only, else >= 1e-6 s) and at the events, at most max_samples
        (default: the map's options) or ValueError.
        """
    @property
    def alpha(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    @property
    def alpha_names(self) -> list[str]:
        ...
    @property
    def dim(self) -> int:
        ...
    @property
    def options(self) -> SimulationOptions:
        ...
    @property
    def policy(self) -> StridePolicy:
        ...
    @property
    def section(self) -> Section:
        ...
    @property
    def system(self) -> HybridSystem:
        ...
class StrideEquation:
    @property
    def name(self) -> str:
        ...
class FixedPointOptions:
    def __init__(self) -> None:
        ...
    @property
    def initial_damping(self) -> float:
        ...
    @initial_damping.setter
    def initial_damping(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_iterations(self) -> int:
        ...
    @max_iterations.setter
    def max_iterations(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def tolerance(self) -> float:
        ...
    @tolerance.setter
    def tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class FixedPointResult:
    @property
    def alpha(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    @property
    def iterations(self) -> int:
        ...
    @property
    def residual(self) -> float:
        ...
    @property
    def stride(self) -> StrideEvaluation:
        ...
    @property
    def z(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
class StabilityReport:
    @property
    def abs_determinant(self) -> float:
        ...
    @property
    def eigenvalues(self) -> typing.Annotated[numpy.typing.NDArray[numpy.complex128], "[m, 1]"]:
        ...
    @property
    def spectral_radius(self) -> float:
        ...
class DlqrResult:
    @property
    def K(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        ...
    @property
    def P(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        ...
    @property
    def closed_loop_eigenvalues(self) -> typing.Annotated[numpy.typing.NDArray[numpy.complex128], "[m, 1]"]:
        ...
def _bind_return_map_calls(cls: typing.Any) -> None:
    """
    Installs the direct __call__ and jacobian of stridemap.ReturnMap on @p cls.
    """
def _clear_thread_interrupt(ident: typing.SupportsInt | typing.SupportsIndex) -> None:
    """
    Withdraws _interrupt_thread(ident).
    """
def _interrupt_thread(ident: typing.SupportsInt | typing.SupportsIndex) -> None:
    """
    Asks the calls running on Python thread `ident` (threading.get_ident()) to raise KeyboardInterrupt at their next poll, until _clear_thread_interrupt(ident).
    """
def _repeat_stride(map: ..., z: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], n: typing.SupportsInt | typing.SupportsIndex, jacobian: bool = False) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
    """
    n evaluations of the core ReturnMap `map` at z in one C++ loop (the GIL released once): the baseline of the Python overhead in benchmarks/bench_strides.py. Returns the last image.
    """
def analyze_stability(A: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, n]"]) -> StabilityReport:
    ...
def dlqr(A: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, n]"], B: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, n]"], Q: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, n]"], R: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, n]"]) -> DlqrResult:
    ...
def fix_coordinate(index: typing.SupportsInt | typing.SupportsIndex, target: typing.SupportsFloat | typing.SupportsIndex) -> StrideEquation:
    """
    Extra equation z[index] = target.
    """
def fix_parameter(index: typing.SupportsInt | typing.SupportsIndex, target: typing.SupportsFloat | typing.SupportsIndex) -> StrideEquation:
    """
    Extra equation alpha[index] = target.
    """
def minimize(f: collections.abc.Callable, x0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], lower: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], upper: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], use_gradient: bool, algorithm: str, local_algorithm: str, max_evaluations: typing.SupportsInt | typing.SupportsIndex, xtol_rel: typing.SupportsFloat | typing.SupportsIndex, ftol_rel: typing.SupportsFloat | typing.SupportsIndex, ftol_abs: typing.SupportsFloat | typing.SupportsIndex, stopval: typing.SupportsFloat | typing.SupportsIndex, initial_step: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], constraints: collections.abc.Sequence[collections.abc.Callable] = [], constraint_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-08) -> ...:
    """
    Bound-constrained minimisation over NLopt (see stridemap.tune).
    """
def minimize_algorithm_uses_gradient(algorithm: str) -> bool:
    ...
def minimize_algorithms() -> list[str]:
    """
    The NLopt algorithm names of this build.
    """
def nlopt_code_message(code: typing.SupportsInt | typing.SupportsIndex) -> str:
    ...
def saltation_matrix(system: HybridSystem, guard: typing.SupportsInt | typing.SupportsIndex, phase: typing.SupportsInt | typing.SupportsIndex, x: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], p: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
    """
    Saltation matrix of a guard for the combined variation of [x; p].
    """
def simulate(system: HybridSystem, phase: typing.SupportsInt | typing.SupportsIndex, x0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], p: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], t_final: typing.SupportsFloat | typing.SupportsIndex, options: SimulationOptions = ...) -> tuple[SimulationResult, list[float], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], list[int]]:
    """
    Simulates a model without policy or section until t_final; returns (result, t, x, phase).
    """
def solve_fixed_point(map: ReturnMap, z0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], alpha0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], free: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], equations: collections.abc.Sequence[StrideEquation], options: FixedPointOptions = ...) -> FixedPointResult:
    """
    Gauss-Newton / Levenberg-Marquardt on z - P(z, alpha) = 0 plus extra equations.
    """
def solve_fixed_point_bounded(map: ReturnMap, z0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], alpha0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], free: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], equations: collections.abc.Sequence[StrideEquation], lower: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], upper: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], options: FixedPointOptions = ...) -> FixedPointResult:
    """
    Bound-constrained fixed-point search (NLopt SLSQP on the squared residual).
    """
STATUS_NAMES: dict = {0: 'ok', 1: 'fell', 2: 'no_touchdown', 3: 'no_liftoff', 4: 'integrator_failure', 5: 'invalid_state', 6: 'section_not_reached', 7: 'constraint_violated', 8: 'invalid_parameter', 9: 'cancelled'}
