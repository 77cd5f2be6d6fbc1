"""Force limits scaled the way the paper's Table IV scales them."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from scenes import Scene
from stability import Contact


def finger_contact_links(scene: Scene) -> set[str]:
    """Every phalanx link of every hand."""
    return {link for limb in scene.robot.limbs.values()
            for finger in limb.finger_links for link in finger}


def scale_limits(
    scene: Scene,
    contacts: Sequence[Contact],
    effector_limits: Mapping[str, float],
    *,
    finger: float = 1.0,
    foot: float = 1.0,
    phalanx_caps: Sequence[bool] | None = None,
) -> tuple[list[Contact], dict[str, float]]:
    """Contacts and effector limits with the hands' grip scaled by ``finger`` and the feet's
    caps by ``foot``.

    The grip of a hand comes from its finger torque (Eq 7), so ``finger`` scales its phalanx
    contacts and its total; palm contacts (the hand resting on the rung) keep their cap.

    Args:
        scene: The scene the contacts come from.
        contacts: Contacts as the scene or the engine gives them.
        effector_limits: Limb -> cap [N].
        finger: Scale on the hands' phalanx caps and totals [-].
        foot: Scale on the feet's caps [-].
        phalanx_caps: Per contact, whether it is a phalanx contact; default: hand contacts
            whose cap equals the phalanx cap ``tau_f / L_f``.
    """
    if phalanx_caps is None:
        phalanx_caps = [
            c.effector in scene.robot.limbs and scene.robot.limbs[c.effector].is_hand
            and abs(c.max_force - scene.robot.limbs[c.effector].finger_force) < 1e-9
            for c in contacts
        ]
    scaled = []
    for contact, is_phalanx in zip(contacts, phalanx_caps, strict=True):
        factor = 1.0
        if is_phalanx:
            factor = finger
        elif contact.effector.endswith("foot"):
            factor = foot
        scaled.append(Contact(contact.position, contact.normal, contact.mu,
                              contact.max_force * factor, contact.effector))
    limits = {}
    for limb, cap in effector_limits.items():
        if limb.endswith("hand"):
            limits[limb] = cap * finger
        elif limb.endswith("foot"):
            limits[limb] = cap * foot
        else:
            limits[limb] = cap
    return scaled, limits
