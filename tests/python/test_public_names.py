"""The package's public names: every name reachable from ``stridemap`` before the package
was arranged in rooms (docs/architecture.md) must stay reachable, and every ``module.attr`` reference
inside the package to one of its own modules must exist.

``PUBLIC`` was generated once from the flat package (commit 13f91e7) and is kept literal on
purpose: it is the record of what users could reach, which no later refactor may shrink.
Each key is a dotted path from ``stridemap`` (``""`` the package itself), each value the
names found there: the package's non-private attributes, and for a module its ``__all__``
and the names it defines. Names that moved under ``stridemap.studies`` are still reached,
through a ``DeprecationWarning`` that names the new place. Public names added since are
listed in ``ADDED`` and must be reachable too.
"""
import ast
import importlib
import pathlib
import pkgutil
import types
import warnings

import pytest

import stridemap as sm

PUBLIC = {
    "": """
        ConstraintViolationError ConvergenceError FactoredMap FallError Family Gait GaitSearch
        IntegratorError InvalidStateError MultipleGaitsWarning NoGaitError NoLiftoffError
        NoTouchdownError ReturnMap RootLocus STATUS SectionNotReachedError Stride StrideError
        StrideLqr Trajectory TuneResult basin closed_loop cmake_dir constrained continuation
        continue_family determinant dlqr factored find_gait find_gaits fixed_point gait
        gait_class gait_search homotopy minitaur models plotting policies pronk_control pronking
        return_map root_locus stability stride_lqr sweep traits tune tuning walking
        pronk_scenarios pronk_tuning minitaur_tuning
    """,
    "basin": """
        APPENDIX_B ClosedLoop QuadraticConstraint SamplingEstimate SosEstimate TABLE_4_2_SPEEDS
        TABLE_4_4 TaylorModel TransitionResult appendix_b_quadratic iterate minitaur_estimate
        plot_transition_matrix quadratic_constraint sample_ellipsoid sampling_estimate
        simulated_transition_matrix sos_estimate table_controller taylor_model
        touchdown_clearance transition_matrix transition_simulation
    """,
    "closed_loop": """
        GAMMA_A_020_REQUESTS ROBUST_BOUNDS ROBUST_INPUTS ROBUST_NAMES ROBUST_START ROBUST_X
        RootLocus StrideLqrDesign basin_objective closed_loop_jacobian closed_loop_map
        gamma_a_020_gaits iterate perturb_at_energy robust_designs root_locus tune_basin
    """,
    "constrained": """
        CONSTRAINT_TOLERANCE FloorCheck RANK_TOLERANCE ReducedEquation accelerations
        complement_basis floor_conditions minimum_norm_torque projector reduced_equation
    """,
    "continuation": """
        Family continue_family nontrivial_eigenvalues stability_changes
    """,
    "determinant": """
        MAX_FLIGHT_SAMPLES TouchdownLaw constant_law flight_map_determinant flight_time
        symmetric_law
    """,
    "factored": """
        FactoredMap G G_HAT lemma1_residual
    """,
    "gait": """
        FixedPoint Gait MultipleGaitsWarning check_request fixed_point forward_speed
        gait_parameter_values passive_map remove_trivial solve_request
    """,
    "gait_search": """
        GaitSearch NoGaitError find_gait find_gaits
    """,
    "homotopy": """
        homotopy
    """,
    "minitaur": """
        ALPHA_SETS DLQR_Q_4_4 DLQR_R_4_4 FiveBarLeg MOTOR_LIMITS Minitaur MotorLimits
        PASSIVE_LEGS PHASE_ORDER StrideDiagnostics Terrain VirtualPivot VppDlqr max_step_down
        recovers stepped_map stride_diagnostics thesis_tables
    """,
    "models": """
        Bounding FiveBarLeg HybridSystem Minitaur Pronking SLIP Terrain parameters
    """,
    "plotting": """
        EVENT_STYLES FAMILY_QUANTITIES plot_eigenvalues plot_family plot_root_locus
        plot_trajectory state_label
    """,
    "policies": """
        BoundingController FixedTouchdown PronkPitchControl SymmetricTouchdown VirtualPivot
    """,
    "pronk_control": """
        PronkPitchControl
    """,
    "pronking": """
        PASSIVE_CHANGES PRONKING_DEFAULTS Pronking
    """,
    "return_map": """
        CONFIRM_FAILURES ReturnMap STATUS Stride Trajectory
    """,
    "stride_lqr": """
        StrideLqr
    """,
    "sweep": """
        CLASS_WIDTH STATUS StoreLockedError StoreRepairWarning UNITS gaits open_store run
    """,
    "traits": """
        ModelTraits Seed has_traits register traits_of
    """,
    "tuning": """
        BasinFraction ScenarioReport Scenarios SpectralRadius TuneResult algorithms minimax
        trajectory_peak tune worst_case
    """,
    "walking": """
        COLLIE2_LIMITS COLLIE2_SWING EnergyCoefficients GaitChoice MaxSpeed PaceRoll
        StabilityLimit SteadyWalk SupportPhase SwingTrajectory TABLE_A1 b_from_max_period
        best_period body_roll choose_gait coefficients energy energy_gradient energy_per_cycle
        energy_per_distance energy_terms feasible_periods gait_choice linear_steady_motion
        max_feasible_speed max_period_pace max_period_pace_linear max_period_pace_simulated
        max_speed max_stride optimal_period peak_swing_acceleration roll simulate_support speed
        speed_bound steady_residual steady_walk stride_limit swing_torque swing_trajectory
        type_b_period walking_speed
    """,
    "walking.energy": """
        EnergyCoefficients TABLE_A1 coefficients energy_gradient energy_per_cycle
        energy_per_distance energy_terms optimal_period
    """,
    "walking.gait_choice": """
        COLLIE2_LIMITS COLLIE2_SWING GaitChoice StabilityLimit best_period choose_gait
        feasible_periods max_feasible_speed
    """,
    "walking.roll": """
        ATOL MAX_EVALUATIONS PaceRoll RTOL SteadyWalk SupportPhase b_from_max_period body_roll
        linear_steady_motion max_period_pace max_period_pace_linear max_period_pace_simulated
        simulate_support steady_residual steady_walk
    """,
    "walking.speed": """
        MaxSpeed SwingTrajectory max_speed max_stride peak_swing_acceleration speed_bound
        stride_limit swing_torque swing_trajectory type_b_period walking_speed
    """,
    "pronk_scenarios": """
        ScenarioResult run_scenario speed_profile steady_gait
    """,
    "pronk_tuning": """
        BOUNDS CASES GAINS GRID HELD_OUT_PITCH_DEG HELD_OUT_STIFFNESS_FACTORS MODEL_ERROR_K7
        ROBUST_BOUNDS ROBUST_DEFAULTS ROBUST_NAMES ROBUST_START ROBUST_STEP ROBUST_X
        SPEED_ERROR_WEIGHT StaircasePitch TRADEOFF TRAINING_PITCH_DEG TRAINING_STIFFNESS_FACTORS
        TUNED_GAINS TUNED_X robust_objective robust_parameters run_robust_scenario scenario_peak
        scenario_set start_state steady_spectral_radius tune_pitch_feedback tune_robust
        tuning_scenarios
    """,
    "minitaur_tuning": """
        HELD_OUT_STEP_AT MARGIN_LIMITS ROBUST_STEP_DOWN ROBUST_X StepDownDesign
        StepDownObjective StepDownTrial TRAINING_STEP_AT TUNED_STEP_DOWN TUNED_X UNTUNED_X
        max_step_down_within_limits robust_step_down_objective step_down_trial
    """,
}

#: Names added after the record was made (kept apart so that the record stays literal).
ADDED = {
    "plotting": """
        animate save_animation strobe frame_times MAX_FRAMES one_axes
    """,
    "maps": """
        Drawing Ground drawing_of drawing
    """,
    "traits": """
        drawing_of
    """,
}

PATHS = [f"{head}.{name}" if head else name for head, names in PUBLIC.items() for name in names.split()]
ADDED_PATHS = [f"{head}.{name}" for head, names in ADDED.items() for name in names.split()]


def resolve(path):
    obj = sm
    for part in path.split("."):
        obj = getattr(obj, part)
    return obj


def test_the_record_is_not_empty():
    # 339 names were public when the list was made; a shrinking list would hide removals
    assert len(PATHS) == 339
    assert len(set(PATHS)) == len(PATHS)


@pytest.mark.parametrize("path", PATHS + ADDED_PATHS)
def test_public_name_reachable(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        assert resolve(path) is not None or path.rsplit(".", 1)[-1].isupper()


def _package_modules():
    out = [sm]
    for info in pkgutil.walk_packages(sm.__path__, prefix="stridemap."):
        if info.name.startswith("stridemap._core"):
            continue
        out.append(importlib.import_module(info.name))
    return out


def _internal_aliases(module):
    """The module-level names of ``module`` bound to a stridemap module."""
    return {name: value for name, value in vars(module).items()
            if isinstance(value, types.ModuleType) and value.__name__.split(".")[0] == "stridemap"}


@pytest.mark.parametrize("module", _package_modules(), ids=lambda m: m.__name__)
def test_internal_module_references_resolve(module):
    """Every ``alias.attr`` read in the source of a package module, where ``alias`` is a
    module-level name bound to a stridemap module (``check = stridemap._util.validate``,
    ``_core``), names an attribute that exists: a misspelt or removed helper
    (``check._show``) fails here, not on the error path that calls it."""
    path = getattr(module, "__file__", None)
    assert path and path.endswith(".py")
    tree = ast.parse(pathlib.Path(path).read_text())
    aliases = _internal_aliases(module)
    missing = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                and isinstance(node.ctx, ast.Load) and node.value.id in aliases:
            target = aliases[node.value.id]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DeprecationWarning)
                if not hasattr(target, node.attr):
                    missing.append(f"line {node.lineno}: {node.value.id}.{node.attr} ({target.__name__})")
    assert not missing, f"{module.__name__}: " + "; ".join(sorted(missing))


#: Old path -> new path of the names that moved (docs/architecture.md, "Names that moved").
MOVED = {
    "minitaur": "studies.minitaur", "minitaur_tuning": "studies.minitaur.tuning", "pronking": "studies.pronking",
    "pronk_scenarios": "studies.pronking.scenarios", "pronk_tuning": "studies.pronking.tuning",
    "closed_loop": "studies.bounding.closed_loop", "determinant": "studies.bounding.determinant",
    "factored": "studies.bounding.factored", "walking": "studies.walking", "FactoredMap": "studies.bounding.FactoredMap",
    "RootLocus": "studies.bounding.RootLocus", "root_locus": "studies.bounding.root_locus",
    "pronk_control": "policies.pronking", "return_map": "maps.return_map", "gait": "gaits.gait",
    "gait_search": "gaits.search", "homotopy": "gaits.homotopy", "stride_lqr": "control.stride_lqr",
    "basin.table_controller": "studies.minitaur.table_controller", "basin.APPENDIX_B": "studies.minitaur.APPENDIX_B",
    "basin.transition_simulation": "studies.minitaur.transition_simulation",
    "basin.touchdown_clearance": "studies.minitaur.touchdown_clearance",
    "plotting.plot_root_locus": "studies.bounding.plot_root_locus",
}


@pytest.mark.parametrize("old", sorted(MOVED))
def test_a_moved_name_warns_and_names_its_new_place(old):
    new = MOVED[old]
    with pytest.warns(DeprecationWarning, match=f"stridemap.{old} moved to stridemap.{new}"):
        obj = resolve(old)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        assert obj is resolve(new)   # the new place itself never warns


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        sm.no_such_name
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        sm.basin.no_such_name


def test_the_generic_rooms_are_reached_without_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        for path in ("ReturnMap", "find_gait", "tune", "basin.sos_estimate", "sweep.gaits", "traits.traits_of",
                     "continuation.continue_family", "constrained.accelerations", "models.Minitaur",
                     "policies.VirtualPivot", "tuning.BasinFraction"):
            resolve(path)
