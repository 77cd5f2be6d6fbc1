"""Torque need: the least share of the joints' torque limits with which a posture holds.

rung's stability test bounds the contact forces (friction pyramids, caps, grip); it does not
ask whether the joints can produce them. This is that question, for a configuration ``q``
and its supporting contacts: a linear program over the contact forces (non-negative weights of
each contact's pyramid edges, within the caps) that balance gravity on the floating base and
minimise the largest share ``|tau_j| / tau_max_j`` of any body joint's static torque

    tau = g(q) - sum_contacts J_c(q)^T f_c

(pinocchio's generalized gravity and the contact points' Jacobians; the finger joints are left
out: their limits are the grip's caps already). A share above 1 means no force distribution
within the contacts' limits lets the robot hold the posture on its joints' torques; inf means
no distribution holds it at all. A finger contact's force is applied to its hand: for the
joints upstream of the hand the Jacobian of the contact point is the same either way.

Solved with scipy's ``linprog`` (HiGHS), about 4-5 ms a posture: too slow for every state
OMPL checks, so the planner applies it to a move's three-point postures at a stride
(:attr:`planner.MoveOptions.torque_share`), and the replay reports it per segment.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.optimize import linprog

from planner.errors import PlannerError
from planner.friction import LimitsTransform
from scenes import Scene
from stability import Contact, ContactSet
from stability.pyramid import edge_directions
from stability.wrench import skew

#: Waypoints of a segment whose torque need is computed: every ``stride``-th, and the last.
SEGMENT_STRIDE = 5


@dataclass(frozen=True)
class TorqueNeed:
    """The least largest share of the joints' torque limits a posture needs.

    Attributes:
        share: max_j |tau_j| / tau_max_j at the best distribution [-] (inf: no distribution
            within the contacts' limits balances the robot).
        joint: The joint at that share (None when ``share`` is inf or there are no joints).
        forces: The distribution's contact forces, shape (n, 3) [N] (None when inf).
        torques: The body joints' static torques at it, name -> [N m] (empty when inf).
    """

    share: float
    joint: str | None
    forces: np.ndarray | None
    torques: Mapping[str, float]

    @classmethod
    def unheld(cls) -> TorqueNeed:
        """The need of a support no distribution balances: inf."""
        return cls(share=math.inf, joint=None, forces=None, torques={})


class TorqueModel:
    """The body joints of ``scene``'s robot with a torque limit, and their contact-point
    Jacobians, for :func:`torque_need`."""

    def __init__(self, scene: Scene) -> None:
        robot = scene.robot
        self.scene = scene
        self.model = scene.model
        self.data = self.model.createData()
        fingers = {j for limb in robot.limbs.values() for finger in limb.fingers for j in finger}
        joints = []
        for name in robot.joint_names:
            v = self.model.joints[self.model.getJointId(name)].idx_v
            if name not in fingers and self.model.effortLimit[v] > 0.0:
                joints.append((name, v))
        #: Names of the joints whose torques are bounded, and their velocity indices.
        self.joints = tuple(name for name, _ in joints)
        self.v_index = np.array([v for _, v in joints], dtype=int)
        self.limits = self.model.effortLimit[self.v_index].copy()
        #: effector name -> the joint its forces act on (its limb's pad frame's parent)
        self.joint_of: dict[str, int] = {}
        for name, limb in robot.limbs.items():
            parent = self.model.frames[scene.frame_id(limb.pad_frame)].parentJoint
            for effector in scene.limb_effectors(name):
                self.joint_of[effector] = parent

    def point_jacobians(self, q: np.ndarray, contact_set: ContactSet) -> np.ndarray:
        """Linear Jacobians of the contact points, each moving with its limb's joint, world
        axes, shape (n, 3, nv)."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        joints = []
        for contact in contact_set.contacts:
            joint = self.joint_of.get(contact.effector)
            if joint is None:
                raise PlannerError(f"torque need: contact effector {contact.effector!r} is no "
                                   f"limb's (expected one of {', '.join(self.joint_of)})")
            joints.append(joint)
        frames = [pin.getJointJacobian(model, data, j, pin.LOCAL_WORLD_ALIGNED) for j in joints]
        J = np.array(frames).reshape(len(joints), 6, model.nv)
        offsets = contact_set.positions - np.array([data.oMi[j].translation for j in joints])
        # v_point = v_joint + omega x offset = v_joint - [offset]x omega
        return J[:, :3] - skew(offsets) @ J[:, 3:]


def torque_need(model: TorqueModel, q, contacts: Sequence[Contact],
                effector_limits: Mapping[str, float] | None = None, *,
                edges: int = 4) -> TorqueNeed:
    """The least largest share of the body joints' torque limits with which ``contacts``
    hold the robot statically at configuration ``q`` (pinocchio layout, shape (nq,)).

    Args:
        model: The robot's :class:`TorqueModel`.
        q: The configuration.
        contacts: The supporting contacts (each of a limb's effectors).
        effector_limits: Caps on each effector's summed normal force [N] (limits of
            effectors without contacts are ignored).
        edges: Sides of each friction pyramid.

    Raises:
        PlannerError: a contact's effector belongs to no limb, or the LP solver fails.
    """
    q = model.scene.robot.check_configuration(q)
    contact_set = ContactSet.build(list(contacts), effector_limits, edges,
                                   allow_unused_limits=True)
    n, r = len(contact_set), contact_set.edges
    directions = edge_directions(contact_set.normals, contact_set.mu, r)  # (n, r, 3)
    jacobians = model.point_jacobians(q, contact_set)  # (n, 3, nv)
    # generalized force of a unit weight on each edge: J_c^T d, shape (nv, n r)
    columns = np.einsum("nkv,nrk->vnr", jacobians, directions).reshape(model.model.nv, n * r)
    gravity = pin.computeGeneralizedGravity(model.model, model.data, q)
    # variables: the edge weights (n r, >= 0), then the share t (>= 0); minimise t
    size = n * r + 1
    cost = np.zeros(size)
    cost[-1] = 1.0
    # the floating base balances: sum J^T f = g on its six rows
    base = np.hstack([columns[:6], np.zeros((6, 1))])
    # |g_a - C_a w| <= t tau_max, as two rows a joint
    actuated = columns[model.v_index]
    limits = model.limits[:, None]
    upper = [np.hstack([-actuated, -limits]), np.hstack([actuated, -limits])]
    bound = [-gravity[model.v_index], gravity[model.v_index]]
    # caps: a contact's normal force (its edges' summed weights) and an effector's sum
    for i, cap in enumerate(contact_set.max_force):
        if math.isfinite(cap):
            row = np.zeros((1, size))
            row[0, i * r:(i + 1) * r] = 1.0
            upper.append(row)
            bound.append(np.array([cap]))
    for name, cap in contact_set.effector_limits.items():
        row = np.zeros((1, size))
        for i in contact_set.members(name):
            row[0, i * r:(i + 1) * r] = 1.0
        upper.append(row)
        bound.append(np.array([cap]))
    problem = {"A_ub": np.vstack(upper), "b_ub": np.concatenate(bound), "A_eq": base,
               "b_eq": gravity[:6], "bounds": (0.0, None)}
    found = linprog(cost, method="highs", **problem)
    if found.status == 4:
        # HiGHS's simplex can stop without a verdict near infeasibility (measured: a tenth
        # of the grip, "model status unknown"); its interior-point method then decides
        found = linprog(cost, method="highs-ipm", **problem)
    if found.status == 2:  # infeasible: no distribution balances the robot
        return TorqueNeed.unheld()
    if found.status != 0:
        raise PlannerError(f"torque need: HiGHS failed ({found.message})")
    weights = found.x[:-1].reshape(n, r)
    forces = np.einsum("nr,nrk->nk", weights, directions)
    torque = gravity[model.v_index] - actuated @ found.x[:-1]
    shares = np.abs(torque) / model.limits
    worst = int(np.argmax(shares)) if len(shares) else None
    return TorqueNeed(
        share=float(shares[worst]) if worst is not None else 0.0,
        joint=None if worst is None else model.joints[worst],
        forces=forces,
        torques=dict(zip(model.joints, torque.tolist(), strict=True)),
    )


def segment_torque_needs(plan, scene: Scene, transform: LimitsTransform | None = None, *,
                         stride: int = SEGMENT_STRIDE) -> list[TorqueNeed]:
    """Per segment of ``plan`` (a :class:`planner.Plan` of ``scene``): the largest torque need
    of its waypoints (every ``stride``-th and the last; a waypoint without contacts needs inf).

    Args:
        plan: The plan.
        scene: Its scene.
        transform: Applied to each waypoint's contacts and the segment's effector limits
            before they are checked (None: as the plan has them).
        stride: Waypoints between those checked.
    """
    if isinstance(stride, bool) or not isinstance(stride, int) or stride < 1:
        raise PlannerError(f"stride {stride!r}: expected an integer >= 1")
    model = TorqueModel(scene)
    result = []
    for segment in plan.segments:
        waypoints = segment.waypoints
        picked = sorted(set(range(0, len(waypoints), stride)) | {len(waypoints) - 1})
        worst = None
        for k in picked:
            waypoint = waypoints[k]
            if not waypoint.contacts:
                worst = TorqueNeed.unheld()
                break
            contacts: Sequence[Contact] = waypoint.contacts
            limits: Mapping[str, float] = dict(segment.effector_limits)
            if transform is not None:
                contacts, limits = transform(contacts, limits)
            need = torque_need(model, waypoint.q, contacts, limits)
            if worst is None or need.share > worst.share:
                worst = need
        result.append(worst)  # a plan's segment has at least one waypoint
    return result
