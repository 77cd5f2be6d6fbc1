"""The text of a failure, rendered from its data (:mod:`ik.failures`)."""

from __future__ import annotations

import math

from ik.failures import (
    Blocked,
    BoundViolation,
    Failure,
    NoContact,
    OutsideJointLimits,
    OutsidePosture,
    SolverFailed,
    Unbalanced,
    Unreachable,
    Unstable,
)


def _hold(hold: str) -> str:
    return "the ground" if hold == "ground" else f"rung {hold}"


def _bound(violation: BoundViolation) -> str:
    v = violation
    if v.measure == "torso_distance":
        return f"torso {v.value:.3f} m from the ladder plane, expected {v.low}-{v.high} m"
    if v.measure == "grasp_height":
        return (f"{v.limb} grasp point {v.value:.3f} m above its rung, expected "
                f"{v.low}-{v.high} m")
    return f"{v.limb} palm yaw {v.value:.1f} deg from the rung axis, expected >= {v.low} deg"


def reason(failure: Failure | None) -> str:
    """What went wrong, for a person to act on ("" for None)."""
    if failure is None:
        return ""
    if isinstance(failure, SolverFailed):
        return (f"placo failed in the {failure.phase} phase at step {failure.step}: "
                f"{failure.placo_kind} QP ({failure.message})")
    if isinstance(failure, Unreachable):
        text = "; ".join(
            f"{m.limb} could not reach {_hold(m.hold)}: {m.position * 1e3:.1f} mm short, "
            f"{m.orientation:.3f} rad off" for m in failure.misses
        )
        if failure.blocking is not None:
            b = failure.blocking
            text += (f" (closest collision: {b.first} / {b.second} at "
                     f"{b.distance * 1e3:.1f} mm)")
        return text
    if isinstance(failure, Blocked):
        return "; ".join(
            f"{p.first} / {p.second} at {p.distance * 1e3:.2f} mm clearance (need "
            f"{failure.need * 1e3:.0f} mm)" for p in failure.pairs
        )
    if isinstance(failure, OutsideJointLimits):
        return (f"joint {failure.joint} = {failure.value:.4f} rad is outside "
                f"[{failure.lower:.3f}, {failure.upper:.3f}]")
    if isinstance(failure, OutsidePosture):
        return "outside the Table III bounds: " + "; ".join(
            _bound(v) for v in failure.violations)
    if isinstance(failure, NoContact):
        return failure.message
    if isinstance(failure, Unstable):
        ratio = failure.strength_ratio
        shown = f"{ratio:.3f}" if math.isfinite(ratio) else "inf"
        text = (f"reachable but unstable: lp strength ratio {shown} > 1 (every force limit "
                "would have to grow by that factor)")
        if failure.com_outside is None:
            text += "; the stance's feasible CoM region is empty at these contacts"
        else:
            text += (f"; the CoM is {failure.com_outside * 1e3:.0f} mm outside the feasible "
                     "CoM region")
        if failure.near_pair is not None:
            p = failure.near_pair
            text += (f"; the collision constraint holds {p.first} / {p.second} at "
                     f"{p.distance * 1e3:.0f} mm")
        return text
    if isinstance(failure, Unbalanced):
        if failure.distance is None:
            return "the balance region is empty: no CoM can be held by that support"
        return (f"stable, but the CoM is {failure.distance * 1e3:.1f} mm outside the balance "
                "region")
    raise TypeError(f"not a failure: {failure!r}")
