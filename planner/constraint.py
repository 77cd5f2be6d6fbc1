"""The holds as an equality constraint on the planning state, for OMPL's constrained planners.

For every holding pad, 6 rows: ``log6(T_hold^-1 T_pad)``, the twist from the hold's pose to
the pad's (its rotation part is the rotation vector of the orientation error [rad], its
linear part the position error to first order [m]). Residual and Jacobian come
from one pinocchio kinematics pass (:func:`pinocchio.computeJointJacobians`), and only the
columns of the planning state are kept (base and body joints: the fingers stay fixed).

:class:`HoldKinematics` is the numpy part (usable without OMPL); :func:`hold_constraint`
wraps it in an ``ompl.base.Constraint`` whose ``project`` is a damped Gauss-Newton that clamps
joints to their limits (IK answers sit exactly on limits, and a projection that leaves them
would make every state near them invalid).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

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


class HoldKinematics:
    """Residual and Jacobian of the hold rows over a :class:`StateLayout`'s vector.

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
        self.data = self.model.createData()
        self.limbs = tuple(limbs)
        self.frames = [scene.frame_id(scene.robot.limbs[limb].pad_frame) for limb in limbs]
        reference = scene.robot.check_configuration(reference)
        pin.framesForwardKinematics(self.model, self.data, reference)
        self.targets = [self.data.oMf[f].copy() for f in self.frames]
        self._inverse_targets = [target.inverse() for target in self.targets]
        self.rows = 6 * len(limbs)
        self._x: np.ndarray | None = None
        self._residual = np.zeros(self.rows)
        self._jacobian = np.zeros((self.rows, layout.dimension))
        self._full = np.zeros((self.rows, self.model.nv))
        # a chain's Jacobian is non-zero only on its joints' columns: keep the state's
        self._columns = layout.v_index
        # bounds of the whole state vector: the base is unbounded, joints within limits
        self._lower = np.concatenate([np.full(layout.offset, -np.inf), layout.joint_lower])
        self._upper = np.concatenate([np.full(layout.offset, np.inf), layout.joint_upper])
        self._all_free = np.ones(layout.dimension, dtype=bool)

    def retarget(self, index: int, placement: pin.SE3) -> None:
        """Set the hold pose of the ``index``-th limb (T_world_pad as a pinocchio SE3)."""
        self.targets[index] = placement.copy()
        self._inverse_targets[index] = placement.inverse()
        self._x = None  # cached residual and Jacobian belong to the old targets

    def _configuration(self, x: np.ndarray) -> np.ndarray:
        return self.layout.to_configuration(x)

    def residual(self, x: np.ndarray) -> np.ndarray:
        """Residual (rows,) at the state vector ``x``: forward kinematics only."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, self._configuration(x))
        residual = self._residual
        k = 0
        for frame, inverse in zip(self.frames, self._inverse_targets, strict=True):
            error = inverse * pin.updateFramePlacement(model, data, frame)
            residual[k: k + 6] = pin.log6(error).vector
            k += 6
        self._x = None  # the Jacobian buffer no longer matches
        return residual

    def evaluate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residual (rows,) and Jacobian (rows, dimension) at the state vector ``x``, from one
        kinematics pass; the returned arrays are buffers overwritten by the next call."""
        if self._x is not None and np.array_equal(x, self._x):
            return self._residual, self._jacobian
        layout = self.layout
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, self._configuration(x))
        residual, full = self._residual, self._full
        k = 0
        for frame, inverse in zip(self.frames, self._inverse_targets, strict=True):
            error = inverse * pin.updateFramePlacement(model, data, frame)
            residual[k: k + 6] = pin.log6(error).vector
            # d log6(T_hold^-1 T_pad) = Jlog6 J_local: the pad's local twist, mapped
            full[k: k + 6] = pin.Jlog6(error) @ pin.getFrameJacobian(model, data, frame,
                                                                    pin.LOCAL)
            k += 6
        # v = M dx: base linear velocity in the base frame, angular through exp3's Jacobian
        jacobian = self._jacobian
        R_base = layout.R_reference @ pin.exp3(x[3:6])
        jacobian[:, :3] = full[:, :3] @ R_base.T
        jacobian[:, 3:6] = full[:, 3:6] @ pin.Jexp3(x[3:6])
        jacobian[:, 6:] = full[:, self._columns]
        self._x = np.array(x, copy=True)
        return residual, jacobian

    def project(self, x: np.ndarray) -> bool:
        """Move ``x`` (in place) onto the holds; True when the residual converged.

        A chord Gauss-Newton: the least-norm step of one Jacobian is reused while it keeps
        shrinking the residual (each step then costs forward kinematics only), the Jacobian is
        refreshed when it stops; joints are clamped to their limits, and a joint on a limit
        whose step points outward is frozen for the rest of the projection.
        """
        lower, upper = self._lower, self._upper
        np.clip(x, lower, upper, out=x)
        # one kinematics pass for the first residual and Jacobian (states handed to a
        # projection are off the holds, so the Jacobian is almost always needed)
        residual, jacobian = self.evaluate(x)
        error = float(np.abs(residual).max())
        if error <= PROJECTION_TOLERANCE:
            return True
        free = self._all_free
        solver = _StepSolver(jacobian, free)
        for _ in range(PROJECTION_ITERATIONS):
            if solver is None:
                _, jacobian = self.evaluate(x)
                solver = _StepSolver(jacobian, free)
            step = solver.step(residual)
            trial = x + step
            if (trial < lower).any() or (trial > upper).any():
                # joints on a limit whose step points outward stay there from now on
                blocked = ((x <= lower) & (step < 0.0)) | ((x >= upper) & (step > 0.0))
                if (blocked & free).any():
                    free = free & ~blocked
                    _, jacobian = self.evaluate(x)
                    solver = _StepSolver(jacobian, free)
                    trial = x + solver.step(residual)
                np.clip(trial, lower, upper, out=trial)
            x[:] = trial
            residual = self.residual(x)
            previous, error = error, float(np.abs(residual).max())
            if error <= PROJECTION_TOLERANCE:
                return True
            if error > 0.5 * previous:  # slow or diverging: refresh the Jacobian
                solver = None
        return False


class _StepSolver:
    """Least-norm steps ``dx`` with ``J dx = -residual`` over the ``free`` columns of one
    Jacobian (its Gram matrix inverted once)."""

    def __init__(self, jacobian: np.ndarray, free: np.ndarray) -> None:
        self.all_free = bool(free.all())
        self.free = free.copy()
        J = jacobian if self.all_free else jacobian[:, self.free]
        gram = J @ J.T
        gram.flat[:: len(gram) + 1] += DAMPING
        # the least-norm map residual -> step, J^T (J J^T)^-1, formed once
        self.pseudo_inverse = J.T @ np.linalg.inv(gram)
        self.size = len(free)

    def step(self, residual: np.ndarray) -> np.ndarray:
        if self.all_free:
            return -(self.pseudo_inverse @ residual)
        step = np.zeros(self.size)
        step[self.free] = -(self.pseudo_inverse @ residual)
        return step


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
