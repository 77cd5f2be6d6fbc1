"""Whole-body stance IK: the seed, the targets, placo's phases, then acceptance checks
independent of placo.

One candidate (:meth:`StanceSolver.solve`):

1. targets (:mod:`ik.targets`): each holding pad's pose, and the fingers that close on a rung;
2. the start (:mod:`ik.seed`): the robot file's seed posture behind the ladder, or the
   caller's configuration exactly (a warm start);
3. the phases (:mod:`ik.phases`): reach, hard holds, balance (the CoM aimed at the Chebyshev
   centre of the stance's feasible CoM region at the converged contacts, or of the region the
   caller gives as ``balance``), settle;
4. acceptance (:mod:`ik.acceptance`): pad errors, clearance, joint limits, Table III,
   contacts and the ``lp`` verdict (and the CoM inside ``balance``), re-measured with
   pinocchio and the scene; the failure comes back as data and as text (:mod:`ik.reasons`).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence

import numpy as np

from ik.acceptance import SCENE_GRAVITY, judge, measure, measure_posture
from ik.candidates import CandidateSpec, ScoreTerms, default_candidates, score
from ik.com_target import chebyshev_centre
from ik.errors import IKInputError
from ik.failures import SolverFailed
from ik.limbs import FEET
from ik.options import IKOptions
from ik.phases import CoMAim, IKStep, PlacoProblem, ReachResult, run_phases
from ik.placo_errors import PlacoSolveError, call_placo
from ik.placo_robot import PlacoRobot
from ik.reasons import reason
from ik.seed import check_seed_posture, heuristic_seed, warm_start
from ik.solution import StanceSolution
from ik.targets import StanceTargets, TargetBuilder
from scenes import ContactExtractionError, Scene, Stance
from stability import CoMRegion, com_region

logger = logging.getLogger(__name__)


def _aim_of(region: CoMRegion) -> CoMAim | None:
    """The Chebyshev centre of ``region``'s polygon as a CoM aim (None when it is empty)."""
    if region.empty:
        return None
    centre = chebyshev_centre(region.polygon)
    return CoMAim(region.frame.lift(centre.point[None, :])[0], centre.radius)


class StanceSolver:
    """Solves stances in one scene; owns a placo robot built for it (not thread-safe).

    Args:
        scene: The scene (its robot, world, holds and limits).
        options: Bounds and tuning.
    """

    def __init__(self, scene: Scene, options: IKOptions | None = None) -> None:
        self.scene = scene
        self.options = IKOptions() if options is None else options
        if not isinstance(self.options, IKOptions):
            raise IKInputError.for_field("options", self.options, "an ik.IKOptions or None")
        scene.frame_id(self.options.torso_frame)  # raises UnknownFrameError
        self.seed_posture = check_seed_posture(scene)
        self.placo = PlacoRobot(scene)
        self.builder = TargetBuilder(scene, self.options)
        self.frame = self.builder.frame
        self.T_pad_hand = self.builder.T_pad_hand
        self.hand_joint = self.builder.hand_joint
        self.closers = self.builder.closers
        model = scene.model
        self.model = model
        robot = scene.robot
        self.finger_joints = tuple(
            joint for limb in robot.limbs.values() for finger in limb.fingers for joint in finger
        )
        soles = [scene.frame_pose(robot.neutral(), robot.limbs[f].pad_frame)[2, 3]
                 for f in FEET]
        #: sole-to-base height at the neutral posture [m]
        self.leg_length = float(-min(soles))
        #: joints whose distance from their limits is scored (fingers are set by closing)
        self.body_joints = np.array(
            [name not in self.finger_joints for name in robot.joint_names], dtype=bool
        )

    # -- pieces --------------------------------------------------------------------------

    def targets(self, stance: Stance, spec: CandidateSpec,
                seed_q: np.ndarray | None = None) -> StanceTargets:
        """The pad and finger targets of ``stance`` for ``spec`` (see
        :meth:`ik.targets.TargetBuilder.build`)."""
        return self.builder.build(stance, spec, seed_q)

    def seed(self, stance: Stance, targets: StanceTargets, spec: CandidateSpec) -> np.ndarray:
        """The heuristic start for ``spec``: the robot file's seed posture, the pelvis behind
        the ladder, the closing hands' fingers closed, shape (nq,)."""
        q = heuristic_seed(self.scene, self.frame, self.seed_posture, stance, targets.pads,
                           spec, self.leg_length, self.options)
        for joint, angle in targets.fingers.items():
            q[self.scene.robot.joint_q_index(joint)] = angle
        return q

    def _aim(self, stance: Stance, balance: CoMRegion | None) -> Callable:
        if balance is not None:
            aim = _aim_of(balance)
            return lambda q: aim

        def stance_aim(q: np.ndarray) -> CoMAim | None:
            try:
                contacts = self.scene.contacts(q, stance)
            except ContactExtractionError as error:
                logger.info("no CoM target: %s", error)
                return None
            limits = self.scene.contact_limits(contacts)
            region = com_region(contacts, self.scene.robot.mass, effector_limits=limits,
                                gravity=SCENE_GRAVITY, tolerance=self.options.region_tolerance)
            if region.empty:
                logger.info("stance %s holds no CoM at these contacts", stance)
            return _aim_of(region)

        return stance_aim

    # -- solve ---------------------------------------------------------------------------

    def solve(
        self,
        stance: Stance,
        seed_q: np.ndarray | None = None,
        spec: CandidateSpec | None = None,
        *,
        balance: CoMRegion | None = None,
        on_step: Callable[[IKStep], None] | None = None,
    ) -> StanceSolution:
        """Solve one candidate of ``stance``; failures come back with a reason.

        Args:
            stance: Which limb holds what (checked against the scene).
            seed_q: The caller's configuration, shape (nq,), to start from exactly (a warm
                start): base and every joint as given, except the fingers of each holding
                hand that must close on its rung (a hand not already on its hold at
                ``seed_q``), which take their closed angles. A limb already on its hold at
                ``seed_q`` keeps that pad pose as its target (``IKOptions.keep_seeded_holds``).
                None: the heuristic seed (:mod:`ik.seed`). The IK is local: the start
                should be collision-free.
            spec: The candidate's variation; the first default candidate if None.
            balance: A feasible CoM region (e.g. ``stability.com_region`` of the contacts of
                the limbs that stay for the next move): the balance phase aims the CoM at
                its Chebyshev centre instead of the stance's own region's, and acceptance
                also requires the CoM inside it.
            on_step: Called with an :class:`ik.IKStep` after every placo step.
        """
        start = time.perf_counter()
        options = self.options
        self.scene.check_stance(stance)
        if not stance.items():
            raise IKInputError.for_field("stance", str(stance),
                                         "a stance with at least one limb on a hold")
        if balance is not None and not isinstance(balance, CoMRegion):
            raise IKInputError.for_field("balance", balance, "a stability.CoMRegion or None")
        if on_step is not None and not callable(on_step):
            raise IKInputError.for_field("on_step", on_step, "a callable taking an IKStep")
        if spec is None:
            spec = default_candidates(1, options)[0]
        elif not isinstance(spec, CandidateSpec):
            raise IKInputError.for_field("spec", spec, "an ik.CandidateSpec or None")
        if seed_q is not None:
            seed_q = self.scene.robot.check_configuration(seed_q)
        targets = self.builder.build(stance, spec, seed_q)
        if seed_q is None:
            q = self.seed(stance, targets, spec)
        else:
            q = warm_start(self.scene, seed_q, targets.fingers)
        if not self.scene.is_collision_free(q, stance=stance):
            # placo's collision constraint is local: it cannot pull a body back out. A warm
            # start routinely touches the hold a moving limb leaves (no longer whitelisted).
            level = logging.INFO if seed_q is not None else logging.WARNING
            logger.log(level, "stance %s: the %s start is in collision; the result may stay so",
                       stance, "given" if seed_q is not None else "heuristic")
        try:
            problem = call_placo(
                lambda: PlacoProblem(self.placo, stance, targets.pads, q, self.frame,
                                     spec.torso_distance, self.finger_joints, options),
                stance=str(stance), phase="setup", step=0)
            result = run_phases(problem, self._aim(stance, balance), options, on_step)
        except PlacoSolveError as error:
            result = ReachResult(q=q, iterations=0, phases=(), aim=None, pads_hard=False,
                                 relaxations=0, stalled=False, error=error)
        return self._accept(stance, targets, spec, result, balance,
                            time.perf_counter() - start)

    def _accept(self, stance: Stance, targets: StanceTargets, spec: CandidateSpec,
                result: ReachResult, balance: CoMRegion | None,
                elapsed: float) -> StanceSolution:
        scene, options = self.scene, self.options
        q = result.q
        posture = measure_posture(scene, self.frame, self.hand_joint, stance, q,
                                  options.torso_frame)
        m = measure(scene, stance, q, targets.pads, posture, options, balance=balance,
                    body_joints=self.body_joints)
        if result.error is not None:
            error = result.error
            diagnosis = SolverFailed(error.phase, error.step, error.failure.kind.value,
                                     error.failure.message)
        else:
            diagnosis = judge(m, options, balance_required=balance is not None)
        success = diagnosis is None
        terms = ScoreTerms(m.verdict.strength_ratio if m.verdict else float("inf"),
                           m.clearance, m.body_margin, success)
        aim = result.aim
        return StanceSolution(
            stance=stance,
            success=success,
            failure=None if success else diagnosis.kind,
            reason=reason(diagnosis),
            q=q,
            joint_names=self.placo.joint_names,
            com=m.com,
            mass=scene.robot.mass,
            contacts=m.contacts,
            effector_limits=m.effector_limits,
            verdict=m.verdict,
            com_target=None if aim is None else aim.point,
            com_region_radius=0.0 if aim is None else aim.radius,
            clearance=m.clearance,
            closest_pair=(m.close_pairs[0].first, m.close_pairs[0].second)
            if m.close_pairs else None,
            limb_errors=m.limb_errors,
            joint_limit_margin=m.body_margin,
            posture=posture,
            score=score(terms, options.score),
            candidate=spec,
            iterations=result.iterations,
            solve_time=elapsed,
            diagnosis=diagnosis,
            phases=result.phases,
            balance_distance=m.balance_outside,
            kept_holds=targets.kept,
        )

    def candidates(
        self, stance: Stance, count: int = 4, seed_q: np.ndarray | None = None,
        specs: Sequence[CandidateSpec] | None = None, *, balance: CoMRegion | None = None,
    ) -> list[StanceSolution]:
        """Solve ``count`` candidates (or ``specs``) and return them best first; a candidate
        whose placo solve raises is a failed candidate (``failure == "solver"``)."""
        specs = list(specs) if specs is not None else default_candidates(count, self.options)
        solutions = [self.solve(stance, seed_q, spec, balance=balance) for spec in specs]
        return sorted(solutions, key=lambda s: -s.score)


def solve_stance(
    scene: Scene,
    stance: Stance | str,
    seed_q: np.ndarray | None = None,
    *,
    candidates: int = 1,
    options: IKOptions | None = None,
    solver: StanceSolver | None = None,
    balance: CoMRegion | None = None,
) -> StanceSolution:
    """Solve a stance: the best of ``candidates`` ranked candidates.

    Args:
        scene: The scene.
        stance: A :class:`scenes.Stance` or a stance string
            (``left_hand=6,right_hand=6,left_foot=2,right_foot=2``).
        seed_q: Start configuration, shape (nq,), or None for the heuristic seed.
        candidates: How many variations to try [-].
        options: Bounds and tuning (ignored when ``solver`` is given).
        solver: A :class:`StanceSolver` to reuse (it caches placo's model).
        balance: A CoM region the pose must also balance in (see :meth:`StanceSolver.solve`).
    """
    solver = solver or StanceSolver(scene, options)
    if isinstance(stance, str):
        stance = scene.parse_stance(stance)
    return solver.candidates(stance, candidates, seed_q, balance=balance)[0]
