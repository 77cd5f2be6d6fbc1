"""Robot-vs-world and robot-vs-self collision queries through pinocchio's broadphase (coal).

All robot and world shapes live in one pinocchio GeometryModel (world objects on the universe
joint). The checked pairs are every robot geometry against every world object, plus robot
pairs that are not neighbours (their links are not joined through links without geometry),
not listed in the robot file's ``self_collision_ignore`` and not touching in the robot's zero
configuration. A whitelist of (robot link, world object) pairs that may touch (built from a
stance by :meth:`CollisionChecker.stance_pairs`) switches pairs off:
:meth:`CollisionChecker.for_pairs` prepares it once (a :class:`PreparedChecker`, cached per
whitelist), so switching between prepared whitelists costs one mask copy instead of
rebuilding the active-pair mask.

Signed distances follow coal 3: negative when penetrating [m].
"""

from __future__ import annotations

import logging
from collections import OrderedDict
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import coal
import numpy as np
import pinocchio as pin

from scenes.errors import ScenesError, UnknownFrameError
from scenes.robot import Robot
from scenes.validation import FieldError
from scenes.world import World

logger = logging.getLogger(__name__)

#: How many prepared whitelists a :class:`CollisionChecker` keeps (least recently used dropped).
PREPARED_CACHE_SIZE = 256


@dataclass(frozen=True)
class Collision:
    """One colliding pair (closer than the margin).

    Attributes:
        first: Robot link name.
        second: World object name, or robot link name for a self collision.
        distance: Signed distance [m], negative when penetrating.
        is_self: True for robot-vs-robot.
    """

    first: str
    second: str
    distance: float
    is_self: bool


class CollisionChecker:
    """Owns the combined geometry model, its data, a kinematics data and a broadphase manager.

    Not thread-safe: each query writes this object's pinocchio data.
    """

    def __init__(self, robot: Robot, world: World) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = self.model.createData()
        self.geometry_model = robot.collision_model.copy()
        self.robot_geometry_count = self.geometry_model.ngeoms
        self.owner: list[str] = [
            robot.geometry_link(i) for i in range(self.robot_geometry_count)
        ]
        for item in world.objects:
            T = item.T_world_object
            placement = pin.SE3(np.array(T[:3, :3]), np.array(T[:3, 3]))
            geometry = pin.GeometryObject(item.name, 0, 0, placement, item.shape.to_coal())
            self.geometry_model.addGeometryObject(geometry)
            self.owner.append(item.name)
        self.world_names = tuple(item.name for item in world.objects)
        self._add_pairs()
        self.geometry_data = pin.GeometryData(self.geometry_model)
        self.broadphase = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(
            self.model, self.geometry_model, self.geometry_data
        )
        for request in self.geometry_data.collisionRequests:
            request.enable_contact = True  # contacts carry the signed distance
        self._pair_first = np.array([cp.first for cp in self.geometry_model.collisionPairs])
        self._pair_second = np.array([cp.second for cp in self.geometry_model.collisionPairs])
        self._half_extents = np.array(
            [local_half_extents(g.geometry) for g in self.geometry_model.geometryObjects]
        )
        self._geometries: dict[str, tuple[int, ...]] = {}
        for index, name in enumerate(self.owner):
            self._geometries[name] = self._geometries.get(name, ()) + (index,)
        self._prepared: OrderedDict[frozenset, PreparedChecker] = OrderedDict()
        self._applied: PreparedChecker | None = None
        self._active = np.ones(len(self._pair_first), dtype=bool)
        self._margin: float | None = None
        self._margin_matrices: dict[float, np.ndarray] = {}
        self._set_margin(0.0)
        self._apply(self.for_pairs(()))

    # -- pair selection ----------------------------------------------------------------------

    def _geometric_parent(self, joint: int, joints_with_geometry: set[int]) -> int:
        """The nearest ancestor joint that carries geometry (0 for the universe)."""
        parent = self.model.parents[joint]
        while parent > 0 and parent not in joints_with_geometry:
            parent = self.model.parents[parent]
        return parent

    def _add_pairs(self) -> None:
        objects = self.geometry_model.geometryObjects
        n_robot = self.robot_geometry_count
        joints = [objects[i].parentJoint for i in range(n_robot)]
        with_geometry = set(joints)
        ignore = {frozenset(pair) for pair in self.robot.self_collision_ignore}
        # neighbours: same joint, or one is the other's nearest ancestor with geometry
        neighbour = set()
        for joint in with_geometry:
            parent = self._geometric_parent(joint, with_geometry)
            neighbour.add(frozenset((joint, parent)))
        candidates = []
        for i in range(n_robot):
            for j in range(i + 1, n_robot):
                if joints[i] == joints[j] or frozenset((joints[i], joints[j])) in neighbour:
                    continue
                if frozenset((self.owner[i], self.owner[j])) in ignore:
                    continue
                candidates.append((i, j))
        # drop robot pairs already touching in the zero configuration
        touching = self._touching_at_neutral(candidates)
        self.self_pairs = tuple(pair for pair in candidates if pair not in touching)
        if touching:
            logger.info(
                "ignoring %d self pairs that touch in the zero configuration: %s",
                len(touching),
                ", ".join(f"{self.owner[i]}/{self.owner[j]}" for i, j in sorted(touching)),
            )
        self.world_pairs = tuple(
            (i, j)
            for i in range(n_robot)
            for j in range(n_robot, self.geometry_model.ngeoms)
        )
        for i, j in self.self_pairs + self.world_pairs:
            self.geometry_model.addCollisionPair(pin.CollisionPair(i, j))
        self.pair_index = {
            (cp.first, cp.second): k for k, cp in enumerate(self.geometry_model.collisionPairs)
        }

    def _touching_at_neutral(self, candidates) -> set[tuple[int, int]]:
        q = self.robot.neutral()
        data = self.model.createData()
        geometry_data = pin.GeometryData(self.geometry_model)
        pin.updateGeometryPlacements(self.model, data, self.geometry_model, geometry_data, q)
        touching = set()
        for i, j in candidates:
            request, result = coal.CollisionRequest(), coal.CollisionResult()
            objects = self.geometry_model.geometryObjects
            if coal.collide(objects[i].geometry, _transform(geometry_data.oMg[i]),
                            objects[j].geometry, _transform(geometry_data.oMg[j]),
                            request, result):
                touching.add((i, j))
        return touching

    # -- whitelist and margin ----------------------------------------------------------------

    def geometries_of(self, name: str) -> list[int]:
        """Geometry indices of a robot link or a world object."""
        indices = self._geometries.get(name)
        if indices is None:
            raise UnknownFrameError(
                f"no robot link with geometry or world object named {name!r}; world objects: "
                f"{', '.join(self.world_names[:12])}{'...' if len(self.world_names) > 12 else ''}"
            )
        return list(indices)

    def stance_pairs(
        self, holds: Mapping[str, str], allow: Iterable[tuple[str, str]] = ()
    ) -> frozenset[tuple[str, str]]:
        """The (robot link, world object) pairs that may touch: each limb's contact links
        with the world object it holds, plus the explicit ``allow`` pairs.

        Args:
            holds: Limb -> name of the world object it holds (``rung_3``, ``ground``).
            allow: Extra (robot link, world object or robot link) pairs.

        Raises:
            UnknownFrameError: for a name that is neither a link with geometry nor an object.
        """
        pairs = set()
        for link, item in allow:
            link, item = str(link), str(item)
            self.geometries_of(link)
            self.geometries_of(item)
            pairs.add((link, item))
        for limb, item in holds.items():
            self.geometries_of(item)
            for link in self.robot.limbs[limb].contact_links:
                if link in self._geometries:
                    pairs.add((link, item))
        return frozenset(pairs)

    def for_pairs(self, allowed: Iterable[tuple[str, str]]) -> PreparedChecker:
        """The checker with the pairs in ``allowed`` switched off, prepared once per whitelist.

        The last :data:`PREPARED_CACHE_SIZE` whitelists are kept; a returned
        :class:`PreparedChecker` stays valid after it leaves the cache.

        Raises:
            UnknownFrameError: for a name that is neither a link with geometry nor an object.
        """
        key = allowed if isinstance(allowed, frozenset) else frozenset(allowed)
        prepared = self._prepared.get(key)
        if prepared is not None:
            self._prepared.move_to_end(key)
            return prepared
        n = self.geometry_model.ngeoms
        matrix = np.ones((n, n), dtype=bool)
        for link, item in key:
            for i in self.geometries_of(link):
                for j in self.geometries_of(item):
                    matrix[min(i, j), max(i, j)] = False
        matrix.setflags(write=False)
        active = matrix[self._pair_first, self._pair_second]
        active.setflags(write=False)
        prepared = PreparedChecker(self, key, matrix, active)
        self._prepared[key] = prepared
        if len(self._prepared) > PREPARED_CACHE_SIZE:
            self._prepared.popitem(last=False)
        return prepared

    @property
    def prepared_count(self) -> int:
        """How many prepared whitelists the cache holds now."""
        return len(self._prepared)

    def _apply(self, prepared: PreparedChecker) -> None:
        """Make ``prepared``'s whitelist the active one (one copy of its mask)."""
        if prepared is self._applied:
            return
        self.geometry_data.setActiveCollisionPairs(self.geometry_model, prepared.matrix, True)
        self._active = prepared.active
        self._applied = prepared

    def _set_margin(self, margin: float) -> None:
        if margin == self._margin:
            return
        if not (np.isfinite(margin) and margin >= 0.0):
            raise FieldError("collision margin", margin, "a finite number >= 0 [m]")
        matrix = self._margin_matrices.get(margin)
        if matrix is None:
            n = self.geometry_model.ngeoms
            matrix = np.full((n, n), float(margin))
            if len(self._margin_matrices) < 16:  # planners alternate a few margins
                self._margin_matrices[margin] = matrix
        self.geometry_data.setSecurityMargins(self.geometry_model, matrix, True, True)
        self._margin = margin

    # -- queries -----------------------------------------------------------------------------

    def is_collision_free(
        self, q: np.ndarray, *, allowed: Iterable[tuple[str, str]] = (), margin: float = 0.0
    ) -> bool:
        """True if no checked, non-allowed pair is closer than ``margin`` [m]."""
        return self.for_pairs(allowed).is_collision_free(q, margin=margin)

    def collisions(
        self, q: np.ndarray, *, allowed: Iterable[tuple[str, str]] = (), margin: float = 0.0
    ) -> list[Collision]:
        """Every checked, non-allowed pair closer than ``margin`` [m], deepest first (see
        :meth:`PreparedChecker.collisions`)."""
        return self.for_pairs(allowed).collisions(q, margin=margin)

    def _is_collision_free(self, prepared: PreparedChecker, q: np.ndarray, margin: float) -> bool:
        self._apply(prepared)
        self._set_margin(margin)
        return not pin.computeCollisions(self.model, self.data, self.broadphase, q, True)

    def _collisions(
        self, prepared: PreparedChecker, q: np.ndarray, margin: float
    ) -> list[Collision]:
        self._apply(prepared)
        self._set_margin(margin)
        pin.updateGeometryPlacements(self.model, self.data, self.geometry_model,
                                     self.geometry_data, q)
        first, second = self._pair_first, self._pair_second
        overlap = boxes_overlap(self.geometry_data, self._half_extents, first, second, margin)
        candidates = np.flatnonzero(overlap & self._active)
        objects = self.geometry_model.geometryObjects
        found: dict[tuple[str, str], Collision] = {}
        for k in candidates:
            i, j = int(first[k]), int(second[k])
            request = coal.CollisionRequest()
            request.security_margin = margin
            request.enable_contact = True
            result = coal.CollisionResult()
            if not coal.collide(objects[i].geometry, _transform(self.geometry_data.oMg[i]),
                                objects[j].geometry, _transform(self.geometry_data.oMg[j]),
                                request, result):
                continue
            distance = min(c.penetration_depth for c in result.getContacts())
            key = (self.owner[i], self.owner[j])
            is_self = j < self.robot_geometry_count
            if key not in found or distance < found[key].distance:
                found[key] = Collision(key[0], key[1], float(distance), is_self)
        return sorted(found.values(), key=lambda c: c.distance)

    def distance(self, q: np.ndarray, first: str, second: str) -> float:
        """Signed distance [m] between two named bodies (robot links or world objects):
        the minimum over their geometries, negative when penetrating."""
        pin.updateGeometryPlacements(self.model, self.data, self.geometry_model,
                                     self.geometry_data, q)
        objects = self.geometry_model.geometryObjects
        best = np.inf
        for i in self.geometries_of(first):
            for j in self.geometries_of(second):
                request, result = coal.DistanceRequest(), coal.DistanceResult()
                value = coal.distance(
                    objects[i].geometry, _transform(self.geometry_data.oMg[i]),
                    objects[j].geometry, _transform(self.geometry_data.oMg[j]),
                    request, result,
                )
                best = min(best, float(value))
        return best


@dataclass(frozen=True, eq=False)
class PreparedChecker:
    """A :class:`CollisionChecker` with one whitelist prepared: get it from
    :meth:`CollisionChecker.for_pairs` (or ``Scene.prepared_checker``), keep it, query it.

    Queries share the checker's data (not thread-safe); switching between prepared whitelists
    copies one mask, and a margin change resets the checker's security margins.

    Attributes:
        checker: The checker it belongs to.
        allowed: The (robot link, world object or link) pairs switched off.
        matrix: Per geometry pair (upper triangle), whether it is checked, shape (n, n).
        active: Per collision pair of the geometry model, whether it is checked, shape (p,).
    """

    checker: CollisionChecker = field(repr=False)
    allowed: frozenset[tuple[str, str]]
    matrix: np.ndarray = field(repr=False)
    active: np.ndarray = field(repr=False)

    def is_collision_free(self, q: np.ndarray, *, margin: float = 0.0) -> bool:
        """True if no checked, non-allowed pair is closer than ``margin`` [m].

        Args:
            q: Configuration, shape (nq,).
            margin: Clearance required [m], >= 0.
        """
        q = self.checker.robot.check_configuration(q)
        return self.checker._is_collision_free(self, q, margin)

    def collisions(self, q: np.ndarray, *, margin: float = 0.0) -> list[Collision]:
        """Every checked, non-allowed pair closer than ``margin`` [m], deepest first.

        Pairs whose world-aligned bounding boxes (inflated by the margin) overlap are checked
        exactly with coal; the broadphase's own per-pair results are not read, since it leaves
        the results of pairs it did not visit stale.
        """
        q = self.checker.robot.check_configuration(q)
        return self.checker._collisions(self, q, margin)

    def checked_pairs(self) -> list[tuple[str, str]]:
        """The (robot link, world object or robot link) name pairs a query tests, without
        repeats, in a fixed order (e.g. to hand an IK its collision pairs)."""
        checker = self.checker
        owner = checker.owner
        pairs = []
        seen = set()
        for i, j in checker.self_pairs + checker.world_pairs:
            pair = (owner[i], owner[j])
            if pair not in self.allowed and pair not in seen:
                seen.add(pair)
                pairs.append(pair)
        return pairs


def boxes_overlap(
    geometry_data: pin.GeometryData,
    half_extents: np.ndarray,
    first: np.ndarray,
    second: np.ndarray,
    inflate: float,
) -> np.ndarray:
    """Whether the world-aligned bounding boxes of geometry pairs overlap.

    Args:
        geometry_data: Placements, already updated for the configuration.
        half_extents: Each geometry's local half extents, shape (n, 3) [m].
        first: First geometry index of each pair, shape (p,).
        second: Second geometry index of each pair, shape (p,).
        inflate: Total growth of each pair's gap test [m] (half added to each box).

    Returns:
        Bool array of shape (p,).
    """
    n = len(half_extents)
    rotations = np.empty((n, 3, 3))
    centres = np.empty((n, 3))
    for k in range(n):
        placement = geometry_data.oMg[k]
        rotations[k] = placement.rotation
        centres[k] = placement.translation
    half = np.einsum("kij,kj->ki", np.abs(rotations), half_extents) + 0.5 * inflate
    return np.all(np.abs(centres[first] - centres[second]) <= half[first] + half[second], axis=1)


def local_half_extents(geometry: coal.CollisionGeometry) -> np.ndarray:
    """Half extents of a primitive's bounding box in its own frame, shape (3,) [m]."""
    if isinstance(geometry, coal.Box):
        return np.asarray(geometry.halfSide, dtype=float)
    if isinstance(geometry, coal.Sphere):
        return np.full(3, geometry.radius)
    if isinstance(geometry, coal.Capsule):
        return np.array([geometry.radius, geometry.radius, geometry.halfLength + geometry.radius])
    if isinstance(geometry, coal.Cylinder):
        return np.array([geometry.radius, geometry.radius, geometry.halfLength])
    raise ScenesError(
        f"unsupported collision geometry {type(geometry).__name__}; rung's scenes use boxes, "
        "spheres, capsules and cylinders"
    )


def _transform(placement: pin.SE3) -> coal.Transform3s:
    return coal.Transform3s(placement.rotation, placement.translation)
