"""Calibration: the values of unknown parameters for which the model's bifurcation values match
given ones (published for a vehicle, or measured on one), as bounded least squares.

A target fixes one of the :data:`QUANTITIES` (the paper's letters: A the Hopf point of the
stationary solution, C the fold of cycles, the nonlinear critical speed, D the end of the
stable symmetric cycles) with a weight; ``base_frequency`` also takes the speed where it is
measured. The residual of a target is ``weight * (computed - value) / value``, except for
``hopf_type`` and ``branch_point_kind``: one-sided constraints, zero when the cycles born at A
have the asked direction (see :class:`bogie.studies.stationary.HopfType`), or the stable
symmetric cycles end at D by the asked bifurcation, with a margin; ``weight`` times the miss in
units of the margin otherwise. A ``prior`` adds ``prior * (u - u_base)`` per unknown (``u``
its scaled value, below), a pull toward the base values that also makes a fit with more
unknowns than targets well posed.

Unknowns vary between bounds, scaled to ``u`` in [0, 1]: logarithmically where they span a
decade or more, linearly otherwise (:class:`Unknown`). The optimiser is scipy's trust-region
reflective least squares (:mod:`bogie.dynamics.fitting`); the Jacobian's columns are evaluated
in parallel on the executor, every evaluation is yielded (and can be stored: a calibration
resumes from its stored evaluations), and the result (:class:`Calibration`) says, per target,
the computed value and relative error; per unknown, the fitted value and whether it sits on a
bound; the sensitivities ``d ln(quantity) / d ln(parameter)`` at the answer, their singular
values, and the parameter combinations the targets do not identify.

A calibration is asked by :class:`CalibrationOptions`, the JSON object of ``bogie calibrate
--spec`` and the body of the service's calibration job (there with ``"kind":
"calibration"``)::

    {"params": {"preset": "reference", "overrides": {"spin_preload": false}},
     "unknowns": [{"name": "lt", "low": 1.0, "high": 1.5}],
     "targets": [{"quantity": "fold_speed", "value": 74.811, "weight": 200}],
     "prior": 0.0, "v_min": 40.0, "v_max": 140.0, "max_evaluations": 200,
     "tolerance": 1e-10}
"""

from __future__ import annotations

# The package, one job a module (each imports only those above it):
#   quantities  what a target can fix: the quantities, the margins, Target, UnreachableError
#   unknown     a parameter to find, its bounds and scale (Unknown)
#   options     the request: its parsing, its models (CalibrationOptions), its rules (validate)
#   measure     the quantities computed on the model (model_quantities, motion_quantities)
#   problem     one evaluation: the residuals at the scaled unknowns (Problem, evaluate)
#   result      what is streamed and kept: Evaluation, Calibration, the calibration document
#   run         the fit itself (calibrate): the start, the search, the least squares
from bogie.studies.calibrate.measure import (
    ASYMMETRIC_POINTS,
    CURVATURE_POINTS,
    MARGIN_GAP,
    model_quantities,
    motion_quantities,
)
from bogie.studies.calibrate.measure import _stability_lost as _stability_lost
from bogie.studies.calibrate.options import (
    CalibrationOptions,
    QuantityName,
    SearchSpec,
    TargetSpec,
    UnknownSpec,
    parse_target,
    parse_unknown,
    request_record,
    validate,
)
from bogie.studies.calibrate.problem import SKIPPED_RESIDUAL, Problem, evaluate, evaluate_staged
from bogie.studies.calibrate.quantities import (
    ASYMMETRIC_END,
    ASYMMETRIC_WINDOW,
    CRITICALITY_MARGIN,
    HOPF_TYPES,
    KIND_MARGIN,
    QUANTITIES,
    SYMMETRY_MARGIN,
    TO_ASYMMETRIC_END,
    TO_END,
    TO_FOLD,
    TYPE_MARGIN,
    Quantity,
    Target,
    UnreachableError,
)
from bogie.studies.calibrate.result import (
    AT_BOUND,
    FORMAT,
    FORMAT_VERSION,
    IDENTIFIED,
    Calibration,
    Evaluation,
    calibration_document,
    evaluations_csv_rows,
    fit_evaluations,
    is_evaluation,
    light_evaluation,
)
from bogie.studies.calibrate.run import UNREACHED_RESIDUAL, calibrate
from bogie.studies.calibrate.unknown import Unknown

__all__ = [
    "ASYMMETRIC_END",
    "ASYMMETRIC_POINTS",
    "ASYMMETRIC_WINDOW",
    "AT_BOUND",
    "CRITICALITY_MARGIN",
    "CURVATURE_POINTS",
    "FORMAT",
    "FORMAT_VERSION",
    "HOPF_TYPES",
    "IDENTIFIED",
    "KIND_MARGIN",
    "MARGIN_GAP",
    "QUANTITIES",
    "SKIPPED_RESIDUAL",
    "SYMMETRY_MARGIN",
    "TO_ASYMMETRIC_END",
    "TO_END",
    "TO_FOLD",
    "TYPE_MARGIN",
    "UNREACHED_RESIDUAL",
    "Calibration",
    "CalibrationOptions",
    "Evaluation",
    "Problem",
    "Quantity",
    "QuantityName",
    "SearchSpec",
    "Target",
    "TargetSpec",
    "Unknown",
    "UnknownSpec",
    "UnreachableError",
    "calibrate",
    "calibration_document",
    "evaluate",
    "evaluate_staged",
    "evaluations_csv_rows",
    "fit_evaluations",
    "is_evaluation",
    "light_evaluation",
    "model_quantities",
    "motion_quantities",
    "parse_target",
    "parse_unknown",
    "request_record",
    "validate",
]
