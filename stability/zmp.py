"""Zero moment point and support polygon, for flat coplanar contacts (comparison with CWS)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from stability.contact import Contact
from stability.contact_set import ContactSet
from stability.errors import NotApplicableError
from stability.lp import Support
from stability.polygon import ConvexPolygon, PlaneFrame
from stability.pyramid import tangent_basis

#: How far contacts may stray from a common plane and normal [m, rad].
COPLANAR_TOLERANCE = 1e-6


@dataclass(frozen=True, eq=False)
class SupportPolygon:
    """The convex hull of coplanar contact points, in the contact plane.

    Attributes:
        frame: The contact plane (normal = the common contact normal).
        polygon: The hull in ``frame`` coordinates [m].
    """

    frame: PlaneFrame
    polygon: ConvexPolygon

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether points, shape (n, 3) [m], project (along the normal) into the polygon."""
        return self.polygon.contains(self.frame.project(points))


def contact_plane(contact_set: ContactSet) -> PlaneFrame:
    """The common plane of flat contacts; raise when contacts are not coplanar with a shared
    normal (ZMP is undefined there)."""
    normal = contact_set.normals[0]
    if np.max(np.linalg.norm(contact_set.normals - normal, axis=1)) > COPLANAR_TOLERANCE:
        distinct = len(np.unique(np.round(contact_set.normals, 6), axis=0))
        raise NotApplicableError(
            f"ZMP needs flat contacts with one common normal; these have {distinct} normals"
        )
    origin = contact_set.positions[0]
    heights = (contact_set.positions - origin) @ normal
    if np.max(np.abs(heights)) > COPLANAR_TOLERANCE:
        raise NotApplicableError(
            "ZMP needs contacts in one plane normal to their common normal; contact heights "
            f"along it differ by {float(np.ptp(heights)):.3g} m"
        )
    t1, t2 = tangent_basis(normal[None, :])
    return PlaneFrame(origin, normal, np.vstack([t1[0], t2[0]]))


def support_polygon(contacts: Sequence[Contact]) -> SupportPolygon:
    """The support polygon of flat coplanar ``contacts``."""
    contact_set = ContactSet.build(contacts)
    frame = contact_plane(contact_set)
    return SupportPolygon(frame, ConvexPolygon.hull_of(frame.project(contact_set.positions)))


def zero_moment_point(frame: PlaneFrame, wrench: np.ndarray, reference: np.ndarray):
    """The ZMP of the contact wrench ``wrench`` (moments about ``reference``) in ``frame``.

    Returns the point, shape (3,) [m], or None when the wrench pulls away from the plane
    (normal force <= 0) and no ZMP exists.
    """
    force, moment = wrench[:3], wrench[3:]
    normal_force = float(force @ frame.normal)
    if normal_force <= 0.0:
        return None
    # Move the reference into the plane, then solve for the point with no tangential moment.
    offset = (reference - frame.origin) @ frame.normal
    base = reference - offset * frame.normal
    moment = moment + np.cross(reference - base, force)
    return base + np.cross(frame.normal, moment) / normal_force


def zmp_support(contact_set: ContactSet, wrench: np.ndarray, options: dict) -> Support:
    """The ZMP criterion as a method: 0 when the ZMP is in the support polygon, else inf."""
    frame = contact_plane(contact_set)
    polygon = ConvexPolygon.hull_of(frame.project(contact_set.positions))
    point = zero_moment_point(frame, wrench, contact_set.reference)
    if point is None or not polygon.contains(frame.project(point))[0]:
        return Support(float("inf"), None)
    return Support(0.0, None)
