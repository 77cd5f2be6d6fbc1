"""PyBullet's contact points as ``stability.Contact`` (the paper's section III.B).

Each engine point between a robot link and a world object becomes one point contact: its
position on the world object, the normal from the object towards the robot, the scene's
friction for that object, and the scene's per-point force limit for that link. Links that
belong to a limb's contact links count for that limb; any other link touching the world (a
knee on a rung) becomes an effector of its own, ``body:<link>``, capped like a foot.
"""

from __future__ import annotations

from collections.abc import Iterable

from scenes import Scene
from sim.physics import EngineContact
from stability import Contact

#: Engine points deeper apart than this are not touching [m].
TOUCH_DISTANCE = 1e-3


def limb_of_link(scene: Scene) -> dict[str, str]:
    """Robot link -> the limb whose contact links include it."""
    owners = {}
    for limb in scene.robot.limbs.values():
        for link in limb.contact_links:
            owners[link] = limb.name
    return owners


def to_contacts(scene: Scene, points: Iterable[EngineContact]) -> list[Contact]:
    """Convert engine contact points to stability contacts with the scene's limits."""
    owners = limb_of_link(scene)
    friction = scene.config.friction
    contacts = []
    for point in points:
        if point.distance > TOUCH_DISTANCE:
            continue
        limb = owners.get(point.link)
        mu = friction.ground if point.world_object == "ground" else friction.rungs
        if limb is None:
            effector = f"body:{point.link}"
            cap = scene.point_force_limit("left_foot", "left_foot")
        else:
            effector = limb
            cap = scene.point_force_limit(limb, point.link)
        contacts.append(Contact(point.position, point.normal, mu, cap, effector))
    return contacts


def effector_limits(scene: Scene, contacts: Iterable[Contact]) -> dict[str, float]:
    """Per-limb caps [N] for the limbs among ``contacts`` (body contacts are uncapped)."""
    limbs = {contact.effector for contact in contacts if not contact.effector.startswith("body:")}
    return {limb: scene.limb_force_limit(limb) for limb in limbs}
