"""Force limits scaled the way the paper's Table IV scales them.

A hand's grip comes from its finger torque (Eq 7), so a finger scale multiplies every FINGERS
effector's caps (each phalanx point and their total); palm and body points keep theirs. The
scene's contacts take their caps from :meth:`scenes.ForceLimits.scaled` (:func:`scaled_contacts`);
a plan's contacts carry the caps of the plan file, so :func:`scale_limits` multiplies those.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from scenes import Effector, ForceLimits, Part
from stability import Contact


def scaled_contacts(
    limits: ForceLimits,
    contacts: Iterable[Contact],
    *,
    finger: float = 1.0,
    foot: float = 1.0,
) -> tuple[list[Contact], dict[str, float]]:
    """``contacts`` recapped by ``limits`` with the grip scaled by ``finger`` [-] and the feet's
    caps by ``foot`` [-], and the caps [N] of the effectors among them (body contacts are
    uncapped, so left out)."""
    contacts = list(contacts)
    scaled = limits.scaled(finger=finger, foot=foot)
    return scaled.recap(contacts), scaled.contact_limits(contacts)


def nominal_finger_torque(limits: ForceLimits) -> float:
    """The finger torque ``limits`` assume [N m] (the robot file's unless scaled); 0 when no
    hand has fingers.

    Raises:
        scenes.SceneConfigError: if the two hands' finger torques differ.
    """
    if not any(grip.fingers for grip in limits.hands.values()):
        return 0.0
    return limits.finger_torque


def grip_scale(limits: ForceLimits, finger_torque: float | None) -> float:
    """``finger_torque`` [N m] over the one ``limits`` assume: the scale on every grip cap
    (Eq 7) [-]; 1 for None or when no hand has fingers."""
    nominal = nominal_finger_torque(limits)
    if finger_torque is None or nominal == 0.0:
        return 1.0
    return finger_torque / nominal


def scale_limits(
    contacts: Sequence[Contact],
    effector_limits: Mapping[str, float],
    *,
    finger: float = 1.0,
    foot: float = 1.0,
) -> tuple[list[Contact], dict[str, float]]:
    """Contacts and effector limits, with caps of their own (a plan's), with the grip scaled by
    ``finger`` [-] and the feet's caps by ``foot`` [-].

    Raises:
        scenes.EffectorError: for an effector name that is no limb part nor body link.
    """
    factors = {Part.FINGERS: finger, Part.SOLE: foot}

    def factor(effector: str) -> float:
        return factors.get(Effector.parse(effector).part, 1.0)

    scaled = [
        Contact(c.position, c.normal, c.mu, c.max_force * factor(c.effector), c.effector)
        for c in contacts
    ]
    limits = {effector: cap * factor(effector) for effector, cap in effector_limits.items()}
    return scaled, limits
