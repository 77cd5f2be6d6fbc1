"""The one place that interprets placo's errors.

placo's C++ solver throws ``placo::problem::QPError``; its Python bindings do not export an
exception class for it (``placo.QPError`` is a plain wrapped class), so it reaches Python as a
``RuntimeError`` whose text placo's translator prefixes with ``"QPError: "``. That prefix is
the error's structure, the only thing that tells a QP failure from any other C++ exception, and
the QP's own wording is the only thing that tells an infeasible problem from a degenerate one:
both are read here and nowhere else. Anything that is not a ``RuntimeError`` is not placo's
failure and propagates unchanged.
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

from ik.errors import IKSolverError

T = TypeVar("T")

#: How placo's exception translator prefixes a QPError's message.
_QP_ERROR_PREFIX = "QPError:"


class PlacoFailureKind(enum.Enum):
    """What went wrong in placo."""

    #: The hard constraints (hard tasks, joint or velocity limits) admit no step.
    INFEASIBLE = "infeasible"
    #: The QP is ill-posed (rank-deficient equalities, a Hessian that is not positive).
    DEGENERATE = "degenerate"
    #: The QP solution holds NaN.
    NUMERICAL = "numerical"
    #: Another C++ exception (loading, a bad frame name, ...).
    OTHER = "other"


#: Fragments of placo 0.10's QPError texts -> their kind (the first that matches wins).
_QP_KINDS = (
    ("Infeasible", PlacoFailureKind.INFEASIBLE),
    ("NaN", PlacoFailureKind.NUMERICAL),
    ("full rank", PlacoFailureKind.DEGENERATE),
    ("Cholesky", PlacoFailureKind.DEGENERATE),
)


@dataclass(frozen=True)
class PlacoFailure:
    """A classified placo error.

    Attributes:
        kind: Its kind.
        message: placo's text, without the QPError prefix.
        qp: True when placo's QP solver raised it (a QPError).
    """

    kind: PlacoFailureKind
    message: str
    qp: bool

    @property
    def recoverable(self) -> bool:
        """True when softening hard tasks may help (an infeasible QP)."""
        return self.kind is PlacoFailureKind.INFEASIBLE


def classify(error: RuntimeError) -> PlacoFailure:
    """The kind of a ``RuntimeError`` raised by placo."""
    text = str(error).strip()
    if not text.startswith(_QP_ERROR_PREFIX):
        return PlacoFailure(PlacoFailureKind.OTHER, text, qp=False)
    message = text[len(_QP_ERROR_PREFIX):].strip()
    for fragment, kind in _QP_KINDS:
        if fragment in message:
            return PlacoFailure(kind, message, qp=True)
    return PlacoFailure(PlacoFailureKind.DEGENERATE, message, qp=True)


class PlacoSolveError(IKSolverError):
    """placo failed while solving; carries the classified :attr:`failure`, the ``phase``
    name and the ``step`` it failed at."""

    def __init__(self, failure: PlacoFailure, *, stance: str, phase: str, step: int) -> None:
        super().__init__(
            f"placo failed on stance {stance} in the {phase} phase at step {step}: "
            f"{failure.kind.value} ({failure.message})"
        )
        self.failure = failure
        self.stance = stance
        self.phase = phase
        self.step = step


def call_placo(function: Callable[[], T], *, stance: str, phase: str, step: int) -> T:
    """``function()``, with placo's ``RuntimeError`` raised as :class:`PlacoSolveError`
    (``raise ... from`` the original)."""
    try:
        return function()
    except RuntimeError as error:
        raise PlacoSolveError(classify(error), stance=stance, phase=phase,
                              step=step) from error
