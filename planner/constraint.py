"""The holds as an equality constraint on the planning state, for OMPL's constrained planners.

For every holding pad, 6 rows: ``log6(T_hold^-1 T_pad)``, the twist from the hold's pose to
the pad's (its rotation part is the rotation vector of the orientation error [rad], its
linear part the position error to first order [m]). Residual and Jacobian come
from one pinocchio kinematics pass (:func:`pinocchio.computeJointJacobians`) over the holding
chains only: the model reduced to the base and the state's joints that move a holding pad
(the fingers, the free limb and any joint outside the state are locked at the layout's
reference), its columns mapped to the planning state's.

:class:`HoldKinematics` is the numpy part (usable without OMPL); :func:`hold_constraint`
wraps it in an ``ompl.base.Constraint`` whose ``project`` is a damped Gauss-Newton that clamps
joints to their limits (IK answers sit exactly on limits, and a projection that leaves them
would make every state near them invalid).
"""

from __future__ import annotations

import functools
import logging
import time
from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from scipy.linalg import blas, lapack

from planner.errors import PlannerInputError
from planner.layout import StateLayout
from scenes import Scene

logger = logging.getLogger(__name__)

#: Largest residual entry at which a projection has converged [m or rad] (the holds are
#: checked to 1 mm and 0.01 rad).
PROJECTION_TOLERANCE = 1e-5
#: Gauss-Newton iterations before a projection gives up.
PROJECTION_ITERATIONS = 30
#: Damping of the Gauss-Newton normal equations [-].
DAMPING = 1e-10
#: Largest distance (2-norm over the state vector [m and rad]) from the state of the last
#: projection's Jacobian at which a projection starts with that Jacobian as its chord
#: instead of a Jacobian pass of its own.
CHORD_REACH = 0.2


class HoldKinematics:
    """Residual and Jacobian of the hold rows over a :class:`StateLayout`'s vector.

    The kinematics run on the holding chains only: the scene's model reduced to the base and
    the state's joints between the base and a holding pad, every other joint locked at the
    layout's reference (the free limb's joints, in the state or not, move no holding pad, so
    their Jacobian columns are zero).

    Args:
        scene: The scene.
        layout: Planning state layout (must include the base).
        limbs: The holding limbs.
        reference: Configuration whose pad poses are the holds, shape (nq,).
    """

    def __init__(self, scene: Scene, layout: StateLayout, limbs: Sequence[str],
                 reference: np.ndarray) -> None:
        if not layout.base:
            raise PlannerInputError("layout.base", False, "a layout with the floating base")
        limbs = list(limbs)
        if not limbs:
            raise PlannerInputError("limbs", limbs, "at least one holding limb")
        self.scene = scene
        self.layout = layout
        self.model = scene.model
        self.limbs = tuple(limbs)
        pads = [scene.robot.limbs[limb].pad_frame for limb in limbs]
        self.frames = [scene.frame_id(pad) for pad in pads]
        reference = scene.robot.check_configuration(reference)
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, reference)
        self.targets = [data.oMf[f].copy() for f in self.frames]
        self.rows = 6 * len(limbs)
        self._chains = _holding_chains(self.model, layout, self.frames)
        self._chain_data = self._chains.model.createData()
        # per hold: the pad's frame id in the chains' model, T_hold^-1, its residual rows
        self._holds = [(self._chains.model.getFrameId(pad), target.inverse(),
                        slice(6 * k, 6 * k + 6))
                       for k, (pad, target) in enumerate(zip(pads, self.targets, strict=True))]
        self._x: np.ndarray | None = None
        self._residual = np.zeros(self.rows)
        self._jacobian = np.zeros((self.rows, layout.dimension))
        self._chain_jacobian = np.zeros((self.rows, self._chains.model.nv))
        #: Bounds of the whole state vector, shape (dimension,): the base is unbounded, the
        #: joints within their limits [m or rad].
        self.lower = np.concatenate([np.full(layout.offset, -np.inf), layout.joint_lower])
        self.upper = np.concatenate([np.full(layout.offset, np.inf), layout.joint_upper])
        # work arrays of the projection, shape (dimension,)
        self._trial = np.zeros(layout.dimension)
        self._outside = np.zeros(layout.dimension, dtype=bool)
        # the last projection's Jacobian with every column free: (its state, its step solver)
        self._chord: tuple[np.ndarray, _StepSolver] | None = None

    def retarget(self, index: int, placement: pin.SE3) -> None:
        """Set the hold pose of the ``index``-th limb (T_world_pad as a pinocchio SE3)."""
        self.targets[index] = placement.copy()
        frame, _, rows = self._holds[index]
        self._holds[index] = (frame, placement.inverse(), rows)
        self._x = None  # cached residual and Jacobian belong to the old targets
        self._chord = None

    def residual(self, x: np.ndarray) -> np.ndarray:
        """Residual (rows,) at the state vector ``x``: forward kinematics only; the returned
        array is a buffer overwritten by the next call."""
        self._pass(x, jacobian=False)
        return self._residual

    def evaluate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residual (rows,) and Jacobian (rows, dimension) at the state vector ``x``, from one
        kinematics pass; the returned arrays are buffers overwritten by the next call (a
        second call at the same ``x``, as OMPL makes for the function then the Jacobian,
        returns them unchanged)."""
        if self._x is not None and np.array_equal(x, self._x):
            return self._residual, self._jacobian
        self._pass(x, jacobian=True)
        self._x = np.array(x, copy=True)
        return self._residual, self._jacobian

    def _pass(self, x: np.ndarray, *, jacobian: bool) -> None:
        """One kinematics pass of the holding chains at ``x``: the residual into its buffer
        and, with ``jacobian``, the Jacobian into its buffer
        (:func:`pinocchio.computeJointJacobians`; else :func:`pinocchio.forwardKinematics`)."""
        chains = self._chains
        model, data = chains.model, self._chain_data
        q = chains.configuration(x)
        if jacobian:
            pin.computeJointJacobians(model, data, q)
        else:
            pin.forwardKinematics(model, data, q)
        self._x = None  # the buffers now hold this pass
        residual, local = self._residual, self._chain_jacobian
        for frame, inverse, rows in self._holds:
            error = inverse * pin.updateFramePlacement(model, data, frame)
            residual[rows] = pin.log6(error).vector
            if jacobian:
                # d log6(T_hold^-1 T_pad) = Jlog6 J_local: the pad's local twist, mapped
                np.dot(pin.Jlog6(error), pin.getFrameJacobian(model, data, frame, pin.LOCAL),
                       out=local[rows])
        if jacobian:
            np.dot(local, chains.velocity_map(x), out=self._jacobian)

    def project(self, x: np.ndarray) -> bool:
        """Move ``x`` (in place) onto the holds; True when the residual converged.

        A chord Gauss-Newton: the least-norm step of one Jacobian is reused while it keeps
        shrinking the residual (each step then costs forward kinematics only), the Jacobian is
        refreshed when it stops; joints are clamped to their limits, and a joint on a limit
        whose step points outward is frozen for the rest of the projection. A projection that
        starts within :data:`CHORD_REACH` of the state of the last Jacobian (as OMPL's steps
        along a geodesic do) starts with that Jacobian as its chord.
        """
        lower, upper = self.lower, self.upper
        trial, outside = self._trial, self._outside
        np.maximum(x, lower, out=x)
        np.minimum(x, upper, out=x)
        residual = self._residual
        solver = None
        if self._chord is not None:
            offset = x - self._chord[0]
            if np.dot(offset, offset) <= CHORD_REACH * CHORD_REACH:
                solver = self._chord[1]
        if solver is None:
            # one kinematics pass for the first residual and the Jacobian
            solver = self._refresh(x, None)
        else:
            self._pass(x, jacobian=False)
        error = _largest(residual)
        if error <= PROJECTION_TOLERANCE:
            return True
        free = None  # every column free, until a joint is frozen on a limit
        for _ in range(PROJECTION_ITERATIONS):
            if solver is None:
                solver = self._refresh(x, free)
            step = solver.step(residual)
            np.add(x, step, out=trial)
            if (np.count_nonzero(np.less(trial, lower, out=outside))
                    or np.count_nonzero(np.greater(trial, upper, out=outside))):
                # joints on a limit whose step points outward stay there from now on
                blocked = ((x <= lower) & (step < 0.0)) | ((x >= upper) & (step > 0.0))
                if free is None:
                    free = np.ones(len(x), dtype=bool)
                if (blocked & free).any():
                    free = free & ~blocked
                    solver = self._refresh(x, free)
                    np.add(x, solver.step(residual), out=trial)
                np.maximum(trial, lower, out=trial)
                np.minimum(trial, upper, out=trial)
            x[:] = trial
            self._pass(x, jacobian=False)
            previous, error = error, _largest(residual)
            if error <= PROJECTION_TOLERANCE:
                return True
            if error > 0.5 * previous:  # slow or diverging: refresh the Jacobian
                solver = None
        return False

    def _refresh(self, x: np.ndarray, free: np.ndarray | None) -> _StepSolver:
        """A kinematics pass with the Jacobian at ``x`` (the residual and Jacobian buffers
        now hold it) and the step solver over its ``free`` columns; with every column free,
        the solver (on its own copy of the Jacobian) becomes the chord later projections near
        ``x`` may start with."""
        self._pass(x, jacobian=True)
        if free is not None:
            return _StepSolver(self._jacobian, free)
        solver = _StepSolver(self._jacobian.copy(), None)
        self._chord = (x.copy(), solver)
        return solver


def _largest(residual: np.ndarray) -> float:
    """The largest magnitude among the residual's entries [m or rad] (a plain max over a
    short list: cheaper than numpy's reduction at 18 entries)."""
    return max(map(abs, residual.tolist()))


class _HoldingChains:
    """The scene's model reduced to the base and the state's joints that move a holding pad,
    every other joint locked at the layout's reference.

    Args:
        model: The reduced pinocchio model: the free flyer, then one-degree-of-freedom joints.
        layout: The planning state layout.
        states: Index in the state vector of each of the model's joints after the free
            flyer, in the model's order, shape (nq - 7,).
    """

    def __init__(self, model: pin.Model, layout: StateLayout, states: np.ndarray) -> None:
        self.model = model
        self.layout = layout
        self._states = states
        self._q = pin.neutral(model)
        # dx -> v of the reduced model, shape (nv, dimension): the joints' columns are fixed,
        # the base's 6x6 block depends on the base rotation
        self._velocity_map = np.zeros((model.nv, layout.dimension))
        self._velocity_map[np.arange(6, model.nv), states] = 1.0
        self._R_reference_T = layout.R_reference.T.copy()

    def configuration(self, x: np.ndarray) -> np.ndarray:
        """The reduced configuration (nq,) of the state vector ``x``: a buffer overwritten by
        the next call."""
        self.layout.write_base(x, self._q)
        self._q[7:] = x[self._states]
        return self._q

    def velocity_map(self, x: np.ndarray) -> np.ndarray:
        """M (nv, dimension) with v = M dx at the state vector ``x``: the base's linear
        velocity in the base frame is R_base^T dp [m/s], its angular velocity Jexp3(r) dr
        [rad/s]; a joint's velocity is its state entry's. A buffer overwritten by the next
        call."""
        rotation = x[3:6]
        velocity_map = self._velocity_map
        # R_base^T = (R_reference exp3(r))^T = exp3(r)^T R_reference^T
        np.matmul(pin.exp3(rotation).T, self._R_reference_T, out=velocity_map[:3, :3])
        velocity_map[3:6, 3:6] = pin.Jexp3(rotation)
        return velocity_map


def _holding_chains(model: pin.Model, layout: StateLayout,
                    frames: Sequence[int]) -> _HoldingChains:
    """The holding chains of the pad ``frames`` (frame ids of ``model``), over ``layout``."""
    kept = set()
    for frame in frames:
        joint = model.frames[frame].parentJoint
        while joint > 1:  # up to the free flyer, joint 1
            kept.add(joint)
            joint = model.parents[joint]
    state_of = {model.getJointId(name): layout.offset + i
                for i, name in enumerate(layout.joints)}
    kept &= set(state_of)
    locked = [joint for joint in range(2, model.njoints) if joint not in kept]
    reduced = pin.buildReducedModel(model, locked, layout.reference)
    # the reduced model's joints after the free flyer, in its order
    names = [reduced.names[joint] for joint in range(2, reduced.njoints)]
    if reduced.nq != 7 + len(names) or reduced.nv != 6 + len(names):
        raise PlannerInputError("layout.joints", names,
                                "one-degree-of-freedom joints after the free flyer")
    states = [state_of[model.getJointId(name)] for name in names]
    return _HoldingChains(reduced, layout, np.array(states, dtype=int))


class _StepSolver:
    """Least-norm steps ``dx = -J^T (J J^T + damping I)^-1 residual`` over the ``free``
    columns (a mask, shape (dimension,); None for all) of one Jacobian J (rows, dimension),
    the others kept at zero: the damped Gram matrix is factored once
    (Cholesky, LAPACK's dpotrf), each step is then a triangular solve pair and a product
    with J^T.

    The Jacobian is borrowed, not copied, when every column is free: hand it a Jacobian
    that stays as it is while the solver is used.
    """

    def __init__(self, jacobian: np.ndarray, free: np.ndarray | None) -> None:
        self.free = free
        self.size = jacobian.shape[1]
        # J^T, shape (free, rows): Fortran-ordered, as LAPACK and BLAS take it, without a copy
        self.transpose = (jacobian if free is None else jacobian[:, free]).T
        # the upper triangle of J J^T + damping I (dsyrk fills only that one)
        gram = blas.dsyrk(1.0, self.transpose, beta=1.0, c=_damping(len(jacobian)), trans=1)
        self.factor, info = lapack.dpotrf(gram, overwrite_a=1)
        if info != 0:  # not positive definite to rounding: J^T (J J^T + damping I)^-1, formed
            self.factor = None
            J = self.transpose.T
            self.pseudo_inverse = J.T @ np.linalg.inv(J @ J.T + _damping(len(J)))

    def step(self, residual: np.ndarray) -> np.ndarray:
        """The step (dimension,) that cancels ``residual`` (rows,) to first order."""
        if self.factor is None:
            reduced = -(self.pseudo_inverse @ residual)
        else:
            multipliers, _ = lapack.dpotrs(self.factor, residual)
            reduced = blas.dgemv(-1.0, self.transpose, multipliers)
        if self.free is None:
            return reduced
        step = np.zeros(self.size)
        step[self.free] = reduced
        return step


@functools.cache
def _damping(rows: int) -> np.ndarray:
    """DAMPING times the identity, shape (rows, rows) (read only)."""
    damping = DAMPING * np.eye(rows)
    damping.flags.writeable = False
    return damping


def hold_constraint(kinematics: HoldKinematics, *, tolerance: float = 1e-4):
    """An ``ompl.base.Constraint`` of the holds (ambient dimension = the layout's, codimension
    = 6 per holding pad) whose projection is :meth:`HoldKinematics.project`."""
    from ompl import base as ob

    class HoldConstraint(ob.Constraint):
        """The holds of one support, for ``ob.ProjectedStateSpace``."""

        def __init__(self) -> None:
            super().__init__(kinematics.layout.dimension, kinematics.rows, tolerance)
            self.kinematics = kinematics
            #: Projections made and the CPU time they took [s].
            self.projections = 0
            self.projection_time = 0.0

        def function(self, x, out) -> None:
            residual, _ = self.kinematics.evaluate(np.asarray(x))
            out[:] = residual

        def jacobian(self, x, out) -> None:
            _, jacobian = self.kinematics.evaluate(np.asarray(x))
            out[:, :] = jacobian

        def project(self, x) -> bool:
            self.projections += 1
            started = time.process_time()
            try:
                return self.kinematics.project(x)
            finally:
                self.projection_time += time.process_time() - started

    return HoldConstraint()
