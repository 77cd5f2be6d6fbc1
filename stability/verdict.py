"""The answer an estimator gives for one stance and load."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from stability.errors import StabilityInputError
from stability.validation import real, require


@dataclass(frozen=True, eq=False)
class Verdict:
    """Whether a stance supports its load, and by what margin.

    Attributes:
        stable: True when ``strength_ratio <= 1``: the contacts, within their force limits,
            can apply ``-w_d``.
        strength_ratio: Least uniform scale on every force limit (per contact and per effector)
            at which the load is supported [-]; ``inf`` when no scale suffices. The paper's
            Table IV "scale factor", made continuous. For ``cone`` and ``zmp``, which ignore
            force limits, 0 when supported and ``inf`` otherwise.
        method: Name of the estimator that produced the verdict.
        forces: Contact forces [N] supporting the load at ``strength_ratio``, shape (n, 3), in
            the order of the contacts; None when the method gives none or nothing supports it.
        residual: Largest error of ``forces`` against the required wrench [N or N m]; 0.0
            when there are no forces.
        exact: False when ``strength_ratio`` comes from the ``lp`` method's fast path: the
            largest share of any cap that ``forces`` use (forces exactly in their pyramids,
            Newton-Euler within 1e-6 of the load), checked to be within 1e-5 relative of a
            certified lower bound on the optimum, and more than 1e-5 away from 1; True for an
            LP optimum (HiGHS) or a method without a fast path.
        solve_time: Wall time the method took [s].
    """

    stable: bool
    strength_ratio: float
    method: str
    forces: np.ndarray | None = None
    residual: float = 0.0
    exact: bool = True
    solve_time: float = 0.0

    def __post_init__(self) -> None:
        ratio = real("Verdict.strength_ratio", self.strength_ratio, allow_inf=True)
        require(ratio >= 0.0, "Verdict.strength_ratio", ratio, "a number >= 0 or inf")
        supported = ratio <= 1.0
        if self.stable != supported:
            raise StabilityInputError.for_field(
                "Verdict.stable", self.stable, f"{supported} for strength_ratio = {ratio!r}"
            )
        if self.forces is not None:
            forces = np.array(self.forces, dtype=float)
            if forces.ndim != 2 or forces.shape[1] != 3:
                raise StabilityInputError.for_field("Verdict.forces", forces.tolist(),
                                                    "an array of shape (n, 3)")
            forces.setflags(write=False)
            object.__setattr__(self, "forces", forces)

    @property
    def margin(self) -> float:
        """``1 - strength_ratio``: the fraction by which every limit could shrink and the stance
        still hold (negative when unstable, ``-inf`` when unsupportable)."""
        return 1.0 - self.strength_ratio

    def to_dict(self) -> dict:
        """The verdict as JSON-ready data (``inf`` becomes the string "inf")."""
        ratio = self.strength_ratio
        return {
            "method": self.method,
            "stable": self.stable,
            "strength_ratio": ratio if math.isfinite(ratio) else "inf",
            "exact": self.exact,
            "residual": self.residual,
            "solve_time": self.solve_time,
            "forces": None if self.forces is None else self.forces.tolist(),
        }
