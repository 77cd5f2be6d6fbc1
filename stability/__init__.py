"""Force-limited contact wrench space (CWS) stability estimation.

Pure numpy/scipy plus the daqp solver: no robot model, simulator or viewer is imported, so
any planner can depend on this package alone::

    from stability import Contact, evaluate
    verdict = evaluate(contacts, com=[0.1, 0.0, 0.9], mass=50.0)
"""

from stability.com_region import CoMRegion, com_region
from stability.contact import Contact
from stability.contact_set import ContactSet
from stability.counts import (
    cumulative_minkowski_counts,
    minkowski_point_bound,
    minkowski_vertex_count,
)
from stability.errors import (
    FieldError,
    InputError,
    NotApplicableError,
    SolverError,
    StabilityError,
    StabilityInputError,
    TooManyVerticesError,
    UnknownEffectorError,
    UnknownMethodError,
)
from stability.evaluate import evaluate
from stability.friction import least_friction_scale
from stability.lp import ForceLimitedProblem, Support
from stability.methods import METHODS, Method, get_method
from stability.minkowski import minkowski_hull, minkowski_sum_vertices
from stability.polygon import ConvexPolygon, PlaneFrame
from stability.pyramid import edge_directions, face_normals, tangent_basis
from stability.verdict import Verdict
from stability.wrench import DEFAULT_GRAVITY, STANDARD_GRAVITY, disturbance_wrench
from stability.zmp import SupportPolygon, support_polygon, zero_moment_point

__all__ = [
    "DEFAULT_GRAVITY",
    "METHODS",
    "STANDARD_GRAVITY",
    "CoMRegion",
    "Contact",
    "ContactSet",
    "ConvexPolygon",
    "FieldError",
    "ForceLimitedProblem",
    "InputError",
    "Method",
    "NotApplicableError",
    "PlaneFrame",
    "SolverError",
    "StabilityError",
    "StabilityInputError",
    "Support",
    "SupportPolygon",
    "TooManyVerticesError",
    "UnknownEffectorError",
    "UnknownMethodError",
    "Verdict",
    "com_region",
    "cumulative_minkowski_counts",
    "disturbance_wrench",
    "edge_directions",
    "evaluate",
    "face_normals",
    "get_method",
    "least_friction_scale",
    "minkowski_hull",
    "minkowski_point_bound",
    "minkowski_sum_vertices",
    "minkowski_vertex_count",
    "support_polygon",
    "tangent_basis",
    "zero_moment_point",
]
